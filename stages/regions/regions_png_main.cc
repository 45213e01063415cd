// Debug tool: renders a stored regions artifact as a PNG.
//
//   demoplan_regions_png work/store/regions/<key>.h5 out.png [scale]
//
// Given a safeset artifact instead, decomposes it with the default
// regions options first. Prints the decomposition's summary and invariant
// figures.

#include <cstdlib>
#include <iostream>
#include <random>
#include <string>

#include "common/error.h"
#include "schemas/artifact.h"
#include "stages/regions/regions.h"
#include "stages/regions/regions_png.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: " << argv[0] << " REGIONS.h5 OUT.png [PIXELS_PER_CELL]\n";
    return 2;
  }
  try {
    const demoplan::Artifact artifact = demoplan::ReadArtifactFile(argv[1]);
    const demoplan::Regions regions =
        artifact.type() == demoplan::SafeSet::kType
            ? demoplan::DecomposeRegions(demoplan::SafeSet::FromArtifact(artifact),
                                         demoplan::RegionsOptions{}, demoplan::SilentReporter())
            : demoplan::Regions::FromArtifact(artifact);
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
    // The control law from 1,000 seeded random region cells.
    std::vector<int> cells;
    for (int c = 0; c < regions.grid.cells(); ++c) {
      if (regions.labels[c] >= 0) cells.push_back(c);
    }
    std::mt19937 rng(1);
    int reached = 0, unsafe_steps = 0;
    std::size_t most_steps = 0;
    for (int trial = 0; trial < 1000 && !cells.empty(); ++trial) {
      const int c = cells[std::uniform_int_distribution<std::size_t>(0, cells.size() - 1)(rng)];
      const auto path = map.PathToGoal(regions.grid.Centre(c));
      reached += !path.empty() && map.InGoal(path.back());
      most_steps = std::max(most_steps, path.size() - 1);
      for (std::size_t i = 1; i < path.size(); ++i) unsafe_steps += !map.SegmentSafe(path[i - 1], path[i]);
    }
    std::cout << "control law from 1,000 random region cells: " << reached
              << " reached the goal, " << unsafe_steps << " unsafe steps, at most " << most_steps
              << " steps (" << regions.count() << " regions)\n";
    std::cout << regions.summary << "\n"
              << "invariants (recomputed): "
              << demoplan::CheckRegionInvariants(regions).dump() << "\n";
  } catch (const demoplan::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
