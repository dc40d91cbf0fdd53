# tools: targets are added by the subsystem's own work.

# ---- link-can: link_demo, candecode, bench_link (scripts tools/candecode, tools/bench-link)
add_library(rig_link_tools STATIC link_print.cpp bench_support.cpp)
rig_public_headers(rig_link_tools)
target_link_libraries(rig_link_tools PUBLIC rig_link)
add_executable(link_demo link_demo.cpp)
target_link_libraries(link_demo PRIVATE rig_link_tools rig_cli)
add_executable(candecode candecode.cpp)
target_link_libraries(candecode PRIVATE rig_link rig_cli)
add_executable(canflood canflood.cpp)
target_link_libraries(canflood PRIVATE rig_link rig_cli)
add_executable(bench_link bench_link.cpp)
target_link_libraries(bench_link PRIVATE rig_link_tools rig_cli Threads::Threads)
# ---- end link-can

# ---- integration: the picture of a run
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(render_run render_run.cpp)
target_link_libraries(render_run PRIVATE rig_route_cli nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_videoio rig_png)

# genmap: large seeded route maps (route/map_generator.hpp) as map files.
add_executable(genmap genmap.cpp)
target_link_libraries(genmap PRIVATE rig_route_gen rig_cli)

# render_run --video: the animation decodes with the frames and size asked for.
rig_add_gtest(render_run_video_test LABEL unit SOURCES tests/render_run_video_test.cpp LIBS opencv_core opencv_videoio)
target_compile_definitions(render_run_video_test PRIVATE RIG_RENDER_RUN="$<TARGET_FILE:render_run>"
                          RIG_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
add_dependencies(render_run_video_test render_run)
