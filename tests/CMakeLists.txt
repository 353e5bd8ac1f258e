# Unit tests (GoogleTest), one executable per subject; image tests are data registered from a list.
include(GoogleTest)

set(RELIEF_UNIT_TESTS test_scene_loader test_obj_loader test_gltf_loader test_bsdf test_microfacet_normals test_embree_subdivision test_compare test_image_diff test_render
    test_tessellation test_lecture_subdivision test_textures
    test_environment_sampling test_tangents test_terminator test_detail)
foreach(name ${RELIEF_UNIT_TESTS})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relief_renderer GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
target_compile_definitions(test_compare PRIVATE RELIEF_BINARY="$<TARGET_FILE:relief>")
add_dependencies(test_compare relief)

include(image_tests.cmake)
# Measured with tests/measure_noise.sh (RMSE after block averaging, seeds 1..8 at the test's spp),
# threshold = 1.5 x the largest. Sensitivity, measured once: 10% less light moves the RMSE to 0.0072
# (materials, rect light), 0.070 (emissive, panel emission) and 0.040 (gltf_box, sky); the glTF box
# turned by 90 degrees gives 0.031. On the normal AOV, sharpness 1 -> 1.5 on the creased cube gives
# 0.050, and Loop -> Catmull-Clark on the icosahedron 0.043.
#   materials         16 spp, 16x16 blocks: 0.0022 .. 0.0045   -> fail 0.0067
#   emissive          16 spp,  8x8 blocks:  0.0052 .. 0.0073   -> fail 0.011
#   gltf_box          16 spp,  8x8 blocks:  0.0023 .. 0.0028   -> fail 0.0041
#   subdiv_creases    16 spp, 16x16 blocks: 0.00082 .. 0.00112 -> fail 0.0017; normals: 0.0154 .. 0.0183 -> 0.0275
#   subdiv_schemes    16 spp, 16x16 blocks: 0.00126 .. 0.00170 -> fail 0.0026; normals: 0.0167 .. 0.0197 -> 0.0295
#   env_royal_esplanade   16 spp, 8x8 blocks: 0.0115 .. 0.0201 -> fail 0.030
#   env_venice_sunset     16 spp, 8x8 blocks: 0.0046 .. 0.0059 -> fail 0.0088
#   gltf_mirror           32 spp, 8x8 blocks: 0.0075 .. 0.0147 -> fail 0.022 (no normal maps: 0.032)
# Against other renderers (reference_images/peer/README.md), 64 spp, 8x8 blocks. Cycles and Mitsuba
# differ from each other by 0.0010 (cc_cube) at this block size; Relief's image mean is within 0.03%
# of Cycles' on both scenes.
#   peer_cc_cube          vs Cycles: 0.0019 .. 0.0021 -> fail 0.0031
#   peer_disp_plane_none  vs Cycles: 0.0015 .. 0.0016 -> fail 0.0024
#   peer_disp_plane_displacement vs Cycles (true displacement, as Cycles makes it): 0.0016 .. 0.0018 -> fail 0.0027
#   peer_disp_plane_bump / _normal vs Mitsuba (both with the Conty Estevez term): 0.0016 .. 0.0018 -> fail 0.0027
#   peer_disp_plane_bump_plain / _normal_plain vs Mitsuba without it: 0.0016 .. 0.0018 -> fail 0.0027
#   (Cycles' own bump term differs from both by 0.028: see reference_images/peer/README.md.)
relief_image_test(materials tests/materials.json materials.exr 16 16 rmse 0.0067)
relief_image_test(emissive tests/emissive.json emissive.exr 16 8 rmse 0.011)
relief_image_test(gltf_box tests/gltf_box.json gltf_box.exr 16 8 rmse 0.0041)
relief_image_test(subdiv_creases tests/subdiv_creases.json subdiv_creases.exr 16 16 rmse 0.0017)
relief_image_test(subdiv_creases_N tests/subdiv_creases.json subdiv_creases.exr 16 1 rmse 0.0275 N.X,N.Y,N.Z)
relief_image_test(subdiv_schemes tests/subdiv_schemes.json subdiv_schemes.exr 16 16 rmse 0.0026)
relief_image_test(subdiv_schemes_N tests/subdiv_schemes.json subdiv_schemes.exr 16 1 rmse 0.0295 N.X,N.Y,N.Z)
relief_image_test(env_royal_esplanade tests/env_royal_esplanade.json env_royal_esplanade.exr 16 8 rmse 0.030)
relief_image_test(env_venice_sunset tests/env_venice_sunset.json env_venice_sunset.exr 16 8 rmse 0.0088)
relief_image_test(gltf_mirror tests/gltf_mirror.json gltf_mirror.exr 32 8 rmse 0.022)
relief_image_test(peer_cc_cube peer/cc_cube/cc_cube_none.json peer/cc_cube/cycles_none.exr 64 8 rmse 0.0031)
relief_image_test(peer_disp_plane_none peer/disp_plane/disp_plane_none.json peer/disp_plane/cycles_none.exr 64 8 rmse 0.0024)
relief_image_test(peer_disp_plane_displacement peer/disp_plane/disp_plane_displacement.json
                  peer/disp_plane/cycles_displacement.exr 64 8 rmse 0.0027)
relief_image_test(peer_disp_plane_bump peer/disp_plane/disp_plane_bump.json peer/disp_plane/mitsuba_bump.exr 64 8 rmse 0.0027)
relief_image_test(peer_disp_plane_normal peer/disp_plane/disp_plane_normal.json peer/disp_plane/mitsuba_normal.exr 64 8 rmse 0.0027)
relief_image_test(peer_disp_plane_bump_plain peer/disp_plane/disp_plane_bump_plain.json
                  peer/disp_plane/mitsuba_plain_bump.exr 64 8 rmse 0.0027)
relief_image_test(peer_disp_plane_normal_plain peer/disp_plane/disp_plane_normal_plain.json
                  peer/disp_plane/mitsuba_plain_normal.exr 64 8 rmse 0.0027)

# Command-line tests: exit codes and messages a user sees.
function(relief_cli_test name exit expect)
  string(REPLACE ";" "|" args "${ARGN}")  # a list cannot cross the command line; run_cli_test splits it
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DRELIEF=$<TARGET_FILE:relief> "-DARGS=${args}" -DEXIT=${exit}
                   "-DEXPECT=${expect}" -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/cli_output/${name}.exr
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_test.cmake
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cli_output)
set(out ${CMAKE_CURRENT_BINARY_DIR}/cli_output)
relief_cli_test(version 0 "relief [0-9]+\\.[0-9]+\\.[0-9]+" --version)
relief_cli_test(unknown_key 1 "unknown_key.json: objects\\[0\\]\\.subdivision\\.sheme: unknown key"
                render tests/bad_inputs/unknown_key.json -o ${out}/unknown_key.exr --quiet)
relief_cli_test(malformed 1 "malformed.json: line 2, column [0-9]+: malformed JSON"
                render tests/bad_inputs/malformed.json -o ${out}/malformed.exr --quiet)
relief_cli_test(loop_quads 1 "Loop subdivision needs a triangle cage; face 0 has 4 vertices"
                render tests/bad_inputs/loop_quads.json -o ${out}/loop_quads.exr --quiet)
relief_cli_test(missing_scene 1 "nothing.json: file not found" render nothing.json -o ${out}/missing_scene.exr)
relief_cli_test(missing_output_folder 1 "output folder does not exist"
                render scenes/tests/emissive.json -o ${out}/no/such/folder.exr --quiet)
relief_cli_test(bad_option 2 "spp" render scenes/tests/emissive.json --spp -1)
relief_cli_test(info_json 0 "\"median_rate\": [0-9]+" info scenes/tests/subdiv_creases.json --json)
relief_cli_test(info_text 0 "edge rates [0-9]+ / [0-9]+ / [0-9]+" info scenes/tests/subdiv_creases.json --dicing-rate 4)
relief_cli_test(diff_size_mismatch 2 "resolution mismatch"
                diff reference_images/materials.exr reference_images/subdiv_creases.exr)
relief_cli_test(diff_fails 1 "verdict: FAIL"
                diff reference_images/subdiv_creases.exr reference_images/subdiv_schemes.exr --fail 0.01)
relief_cli_test(diff_passes 0 "verdict: PASS"
                diff reference_images/subdiv_creases.exr reference_images/subdiv_creases.exr --fail 0)

# The benchmark is not a timed test: this only checks that it runs and reports.
relief_cli_test(embree_backend 0 "Embree subdivision grids"
                render scenes/tests/subdiv_schemes.json --subdivision embree --spp 1 --width 64 --height 32 -o ${out}/embree_backend_render.exr)
relief_cli_test(embree_fallback_warning 0 "warning: object '[^']+': Embree's subdivision geometry is Catmull-Clark only, this object is loop"
                render scenes/tests/subdiv_schemes.json --subdivision embree --spp 1 --width 64 --height 32 -o ${out}/embree_fallback_render.exr)
relief_cli_test(bake_normal 0 "baked object 'wall' to .*bake_normal_map.png: 64x64, directx"
                bake-normal scenes/showcase/wall.json -o ${out}/bake_normal_map.png --resolution 64 --convention directx)
relief_cli_test(bake_normal_no_object 1 "no object named 'nobody'"
                bake-normal scenes/showcase/wall.json -o ${out}/bake_normal_none.png --object nobody)
relief_cli_test(bench_runs 0 "bare Embree replay of the same rays" bench scenes/tests/emissive.json --spp 1)
