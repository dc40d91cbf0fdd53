// planning_host_learn: standalone front end of `planning_host learn` (see learn_cli.hpp).
#include "planning_host/learn/learn_cli.hpp"

int main(int argc, char** argv) { return rig::learn::learn_main(argc, argv); }
