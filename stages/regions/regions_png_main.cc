// Debug tool: renders a stored regions artifact as a PNG.
//
//   demoplan_regions_png work/store/regions/<key>.h5 out.png [scale]
//
// Prints the decomposition's summary and invariant figures.

#include <cstdlib>
#include <iostream>
#include <string>

#include "schemas/artifact.h"
#include "schemas/error.h"
#include "stages/regions/regions.h"
#include "stages/regions/regions_png.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: " << argv[0] << " REGIONS.h5 OUT.png [PIXELS_PER_CELL]\n";
    return 2;
  }
  try {
    demoplan::ReadOptions read;
    read.expected_type = demoplan::Regions::kType;
    const demoplan::Regions regions =
        demoplan::Regions::FromArtifact(demoplan::ReadArtifactFile(argv[1], read));
    const int scale = argc > 3 ? std::atoi(argv[3]) : 3;
    const demoplan::RegionMap map(regions);
    // A few control-law paths from evenly spread region cells.
    std::vector<std::vector<Eigen::Vector2d>> paths;
    const int step = std::max(1, regions.grid.cells() / 24);
    for (int c = 0; c < regions.grid.cells(); c += step) {
      for (int k = c; k < std::min(c + step, regions.grid.cells()); ++k) {
        if (regions.labels[k] > 0) {
          paths.push_back(map.PathToGoal(regions.grid.Centre(k)));
          break;
        }
      }
    }
    demoplan::WriteRegionsPng(regions, argv[2], std::max(1, scale), paths);
    std::cout << regions.summary << "\n"
              << "invariants (recomputed): "
              << demoplan::CheckRegionInvariants(regions).dump() << "\n";
  } catch (const demoplan::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
