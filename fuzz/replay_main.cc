// Runs a fuzz target's entry point on files (its seed corpus and the crash inputs kept as
// regressions) without libFuzzer: `fuzz_X_replay FILE_OR_DIR...`. Built in every build, run by
// ctest, so a fixed crash stays fixed.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  long n = 0;
  for (int i = 1; i < argc; ++i) {
    std::vector<fs::path> files;
    if (fs::is_directory(argv[i])) {
      for (const auto& e : fs::recursive_directory_iterator(argv[i]))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::exists(argv[i])) {
      files.push_back(argv[i]);
    } else {  // a wrong path must not make the replay pass on nothing
      std::fprintf(stderr, "%s: no such file or folder\n", argv[i]);
      return 2;
    }
    for (const fs::path& p : files) {
      // Named before it runs: if it crashes, ctest's output ends with the culprit.
      std::fprintf(stderr, "replaying %s\n", p.c_str());
      std::ifstream in(p, std::ios::binary);
      const std::string s((std::istreambuf_iterator<char>(in)), {});
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
      ++n;
    }
  }
  std::printf("replayed %ld input(s)\n", n);
  return n > 0 ? 0 : 1;
}
