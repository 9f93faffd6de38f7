# A plain C99 program that includes only lol/lol.h: kept valid C by being built and run by ctest.
add_executable(lol_c_example c_example.c)
target_link_libraries(lol_c_example PRIVATE lol::lol)
set_target_properties(lol_c_example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
lol_own_code(lol_c_example)

# The main job until the reference trainer lands: the loss and its gradient on a synthetic pair of
# frames (a sprite that moves), printed.
add_executable(lol_synthetic_pair synthetic_pair.cpp)
target_link_libraries(lol_synthetic_pair PRIVATE lol::lol)
lol_own_code(lol_synthetic_pair)

# The estimator pipeline on a synthetic game with a HUD: the static mask, r_t, the dataset radius.
add_executable(lol_estimate_light_cones estimate_light_cones.cpp)
target_link_libraries(lol_estimate_light_cones PRIVATE lol::lol)
lol_own_code(lol_estimate_light_cones)

add_subdirectory(trainer)
