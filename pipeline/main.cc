#include "pipeline/cli.h"

int main(int argc, char** argv) { return demoplan::RunCommandLine(argc, argv); }
