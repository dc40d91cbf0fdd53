# util: low-level pieces with no domain in them, for every host, the link and the tools.
# rig_cli is the one option parser of every command (util/cli.hpp over Debian's CLI11).
add_library(rig_cli INTERFACE)
target_include_directories(rig_cli INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(rig_cli INTERFACE CLI11::CLI11)

