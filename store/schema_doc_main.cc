// vida_schema_doc DOC: rewrites the results table of DOC (docs/schema.md) from the engine's
// output table, so the documentation lists exactly the columns a database has. Run by
// `cmake --build build --target schema_doc`; ResultSchema.DocsAndDatabaseColumnsAgree fails
// while the file is stale.
#include <cstdio>
#include <fstream>
#include <sstream>

#include "store/results_table.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: vida_schema_doc docs/schema.md\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "vida_schema_doc: cannot read %s\n", argv[1]);
    return 1;
  }
  std::ostringstream text;
  text << in.rdbuf();
  in.close();
  auto doc = vida::store::WithResultsTable(text.str());
  if (!doc) {
    std::fprintf(stderr, "vida_schema_doc: %s: %s\n", argv[1], doc.error().c_str());
    return 1;
  }
  if (*doc == text.str()) return 0;  // up to date: the file is not touched
  std::ofstream out(argv[1], std::ios::binary | std::ios::trunc);
  out << *doc;
  if (!out.flush()) {
    std::fprintf(stderr, "vida_schema_doc: cannot write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
