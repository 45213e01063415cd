# The fuzz targets: fuzz_<name>.cc each, seeded from corpus/<name>/. A new
# reader gets its target by adding its name here and its fuzz_<name>.cc.
set(DEMOPLAN_FUZZ_TARGETS
  csv        # CSV session logs (ReadCsvSession)
  manifest   # dataset.yaml (IngestDataset on a dataset folder)
  params     # parameters files (ParseParamsFile)
  hdf5       # HDF5 session logs (Hdf5Demos, ReadHdf5Session)
  bag        # ROS 1 bags of JointState (BagTopics, ReadBagSession)
  urdf       # robot models (RobotModel::FromString)
)
