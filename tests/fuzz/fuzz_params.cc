// The parameters-file reader on arbitrary bytes, against declarations of
// every kind.
#include "common/params.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

struct Options {
  int k = 8;
  double rate = 25.0;
  bool flag = true;
  std::string name = "x";
  std::string smoother = "whittaker";
  int landmarks = 0;
};

const std::map<std::string, demoplan::ParamDecl>& Decls() {
  static const std::map<std::string, demoplan::ParamDecl> decls = [] {
    static const auto table =
        demoplan::ParamTable<Options>("stage")
            .Int("k", &Options::k, 1, 1000, "an integer")
            .Double("rate", &Options::rate, 0, 1e6, "a number")
            .Bool("flag", &Options::flag, "a boolean")
            .String("name", &Options::name, "a text")
            .Choice("smoother", &Options::smoother, {"none", "whittaker", "savgol"}, "a choice")
            .Int("landmarks", &Options::landmarks, 0, 1e6, "with a keyword", {{"auto", -1}})
            .Choice("planning.embedding", &Options::name, {"svd", "isomap"}, "shared");
    std::map<std::string, demoplan::ParamDecl> m;
    for (const auto& d : table.Decls()) m[d.name] = d;
    return m;
  }();
  return decls;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  demoplan::fuzz::ExpectOnlyInputErrors(
      [&] { demoplan::ParseParamsFile(text, "params.yaml", Decls()); });
  return 0;
}
