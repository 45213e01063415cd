# What the tests share: made-up worlds (a whole synthetic run for the
# report, a planning world, graphs with crossings, manifolds, recorded-like
# trajectories), the brute-force ST-Isomap definition, and the helpers that
# run the binary or decode figures. Headers only, but for the synthetic run.
demoplan_library(testing SOURCES synthetic_world.cc PUBLIC_LINK demoplan::reports)
