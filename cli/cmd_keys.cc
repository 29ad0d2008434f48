// vida keys generate | allow: CURVE keys for authenticated workers.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cli/commands.h"
#include "cli/common.h"
#include "proto/curve.h"

namespace vida::cli {

void AddKeysCommands(CLI::App& app, int& exit_code) {
  CLI::App* keys = app.add_subcommand("keys", "CURVE keys for authenticated workers");
  keys->require_subcommand(1);
  auto ko = std::make_shared<std::pair<std::string, std::string>>("keys", "");
  CLI::App* gen =
      keys->add_subcommand("generate", "make a key pair: DIR/NAME.key (secret) and DIR/NAME.pub");
  gen->add_option("--dir", ko->first, "keys folder")->capture_default_str();
  gen->add_option("--name", ko->second, "key name: scheduler, or a worker's name")->required();
  gen->callback([ko, &exit_code] {
    auto k = proto::GenerateKeyPair();
    if (!k) BadInput(k.error());
    auto path = proto::WriteKeyPair(ko->first, ko->second, *k);
    if (!path) BadInput(path.error());
    std::printf("wrote %s (secret: keep it on this machine) and %s.pub\npublic key %s\n",
                path->c_str(), (std::filesystem::path(ko->first) / ko->second).c_str(),
                k->public_key.c_str());
    exit_code = kOk;
  });
  auto ka = std::make_shared<std::pair<std::string, std::vector<std::string>>>(
      "keys", std::vector<std::string>{});
  CLI::App* allow =
      keys->add_subcommand("allow", "admit workers: copy their NAME.pub into DIR/allowed/");
  allow->add_option("--dir", ka->first, "the scheduler's keys folder")->capture_default_str();
  allow->add_option("PUB", ka->second, "workers' public key files")->required();
  allow->callback([ka, &exit_code] {
    for (const std::string& f : ka->second) {
      auto dest = proto::AllowKey(ka->first, f);
      if (!dest) BadInput(dest.error());
      std::printf("allowed %s -> %s\n", f.c_str(), dest->c_str());
    }
    exit_code = kOk;
  });
}

}  // namespace vida::cli
