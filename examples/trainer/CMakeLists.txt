# lol_reference_trainer: a small EDM diffusion world model on a mini-Breakout, trained with and
# without LoL, evaluated and reported (README's main job).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

add_library(lol_trainer_core STATIC
  breakout.cpp
  edm.cpp
  images.cpp
  network.cpp)
target_include_directories(lol_trainer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lol_trainer_core PUBLIC lol::lol Eigen3::Eigen PRIVATE PNG::PNG PkgConfig::PLPLOT)
target_compile_features(lol_trainer_core PUBLIC cxx_std_17)
lol_own_code(lol_trainer_core)

add_executable(lol_reference_trainer trainer.cpp)
target_link_libraries(lol_reference_trainer PRIVATE lol_trainer_core CLI11::CLI11
                      nlohmann_json::nlohmann_json Threads::Threads)
lol_own_code(lol_reference_trainer)
