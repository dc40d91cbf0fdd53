# tests: targets are added by the subsystem's own work.
