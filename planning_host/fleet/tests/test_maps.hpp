// test_maps: the maps the fleet planner's tests share (an inline map, the paper's map).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "route/route_map.hpp"

namespace rig::planning::fleet::test {

inline route::RouteMap map_of(const char* text) {
  auto parsed = route::RouteMap::parse(text, "inline");
  if (auto* e = std::get_if<route::MapError>(&parsed)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(parsed);
}

inline route::RouteMap etl1975() {  // needs RIG_MAPS_DIR
  auto loaded = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  if (auto* e = std::get_if<route::MapError>(&loaded)) ADD_FAILURE() << e->to_string();
  return std::get<route::RouteMap>(loaded);
}

}  // namespace rig::planning::fleet::test
