# planning_host: targets are added by the subsystem's own work.
add_subdirectory(learn)
