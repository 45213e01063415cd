// The URDF loader on arbitrary text, with collision meshes confined to a
// scratch folder that holds one small STL.
#include "robot/robot_model.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace demoplan;
  static const std::filesystem::path base = [] {
    const auto dir = fuzz::Scratch() / "robot";
    std::filesystem::create_directories(dir / "meshes");
    std::ofstream(dir / "meshes" / "tri.stl")
        << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
           "endloop\nendfacet\nendsolid t\n";
    return dir;
  }();
  RobotLoadOptions options;
  options.roots = {base.string()};
  options.max_mesh_bytes = 1 << 20;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::ExpectOnlyInputErrors(
      [&] { RobotModel::FromString(text, base.string(), "robot.urdf", options); });
  return 0;
}
