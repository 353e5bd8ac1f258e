# Unit tests (GoogleTest), one executable per subject; image tests are data registered from a list.
include(GoogleTest)

set(RELIEF_UNIT_TESTS test_scene_loader test_animation test_parametric test_obj_loader test_gltf_loader test_bsdf test_microfacet_normals test_embree_subdivision test_compare test_image_diff test_render
    test_tessellation test_lecture_subdivision test_textures
    test_environment_sampling test_tangents test_terminator test_detail test_sampler)
foreach(name ${RELIEF_UNIT_TESTS})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relief_renderer GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE RELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
target_compile_definitions(test_compare PRIVATE RELIEF_BINARY="$<TARGET_FILE:relief>")
add_dependencies(test_compare relief)

include(image_tests.cmake)
relief_regress_suite(reference_images/suite.json)
relief_regress_suite(reference_images/peer/suite.json)
# Command-line tests: exit codes and messages a user sees. They run in the repository's root unless
# cli_working_dir names another folder.
function(relief_cli_test name exit expect)
  string(REPLACE ";" "|" args "${ARGN}")  # a list cannot cross the command line; run_cli_test splits it
  if(NOT DEFINED cli_working_dir)
    set(cli_working_dir ${PROJECT_SOURCE_DIR})
  endif()
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DRELIEF=$<TARGET_FILE:relief> "-DARGS=${args}" -DEXIT=${exit}
                   "-DEXPECT=${expect}" -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/cli_output/${name}.exr
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_test.cmake
           WORKING_DIRECTORY ${cli_working_dir})
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cli_output)
set(out ${CMAKE_CURRENT_BINARY_DIR}/cli_output)
relief_cli_test(version 0 "relief [0-9]+\\.[0-9]+\\.[0-9]+" --version)
relief_cli_test(embree_differences_warn 0 "object 'sharpness 1': Embree's subdivision surface differs from OpenSubdiv's here: semi-sharp creases"
                info scenes/tests/subdiv_creases.json --subdivision embree)
# Cages the Embree back end would get wrong: it refuses vertices of more than 64 edges (it dropped
# their faces), and says where its surface differs (boundary creases under boundary none).
relief_cli_test(embree_valence 0 "object 'cone': Embree drops the faces around a vertex of more than 64 edges, it has one of 65; it is tessellated by OpenSubdiv instead"
                info tests/scenes/cone65.json --subdivision embree)
relief_cli_test(embree_boundary_creases 0 "object 'grid': Embree's subdivision surface differs from OpenSubdiv's here: creases on boundary edges under boundary none"
                info tests/scenes/boundary_creases.json --subdivision embree)
# A face wound against its neighbours is named (OpenSubdiv creased its edges without a word).
# An OBJ rendered directly is its flat cage: its crease tags are named as unused, not dropped in silence.
relief_cli_test(direct_obj_tags_unused 0 "catmark_cubes_semisharp.obj: its [0-9]+ crease, [0-9]+ corner and 0 hole tags apply only when it is subdivided"
                info scenes/assets/subdiv/opensubdiv/catmark_cubes_semisharp.obj)
relief_cli_test(reversed_face 0 "reversed_face.obj: object 'cube': 4 edge\\(s\\) between faces wound against each other \\(face 0, most likely, is reversed\\)"
                info tests/scenes/reversed_face.json)
relief_cli_test(unknown_command 2 "unknown command 'frobnicate' \\(the commands: render, info" frobnicate)
relief_cli_test(option_before_command 2 "'--quiet' is an option of render, .* and goes after the command: relief render --quiet"
                --quiet render scenes/default.json)
relief_cli_test(option_before_unknown_command 2 "'--threads' is an option of render, .*: relief render --threads"
                --threads 2 frobnicate)
relief_cli_test(unknown_option_without_command 2 "unknown option '--frobnicate': a command comes first \\(the commands: render"
                --frobnicate)
relief_cli_test(help 0 "Usage: .*relief \\[OPTIONS\\] SUBCOMMAND" --help)
relief_cli_test(option_out_of_range 2 "^relief: error: --spp: Value 0 not in range 1 to 16777216"
                render scenes/default.json --spp 0 -o ${out}/option_out_of_range.exr)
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
relief_cli_test(no_stochastic_textures 0 "rendered scenes/default.json: 32x24, 2 spp"
                render scenes/default.json --width 32 --height 24 --spp 2 --no-stochastic-textures -o ${out}/no_stochastic.exr)
relief_cli_test(info_json 0 "\"median_rate\": [0-9]+" info scenes/tests/subdiv_creases.json --json)
relief_cli_test(info_json_evaluated 0 "\"evaluated_vertices\": [1-9][0-9]*" info scenes/tests/subdiv_creases.json --json)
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
# UVs over 100 x 100 unit squares: refused at once (every repeat was evaluated: minutes at any resolution).
relief_cli_test(bake_normal_wide_uvs 1 "object 'wide': its UVs cover 10000 unit squares; a bake repeats the map over at most 64"
                bake-normal scenes/tests/bake_wide_uvs.json -o ${out}/bake_wide_uvs.png --resolution 16)
# Thin diagonal UVs (one unit square of area, boxes of thousands): the scan was bounded by the area
# only, and took about an hour at 1024^2; the bounding boxes it scans are counted first.
relief_cli_test(bake_normal_thin_uvs 1 "object 'thin': its UV triangles' bounding boxes span [0-9]+ unit squares of the map \\(thin or stretched UV triangles\\)"
                bake-normal tests/scenes/bake_thin_uvs.json -o ${out}/bake_thin_uvs.png --resolution 16)
set_tests_properties(cli.bake_normal_thin_uvs PROPERTIES TIMEOUT 30)
# The count past 2^31 (it printed -2147478710 unit squares).
relief_cli_test(bake_normal_huge_uvs 1 "object 'wide': its UVs cover 2500000000 unit squares"
                bake-normal scenes/tests/bake_huge_uvs.json -o ${out}/bake_huge_uvs.png --resolution 16)
# Each command's output kind is checked before the work: a .jpg normal map, OBJ text in a .exr.
relief_cli_test(bake_normal_jpg 1 "bake_normal.jpg: a normal map is written as a float .exr or a 16-bit .png"
                bake-normal scenes/showcase/wall.json -o ${out}/bake_normal.jpg --resolution 16)
relief_cli_test(tessellate_exr 1 "tessellate_exr.exr: the tessellated meshes are written as OBJ text"
                tessellate scenes/tests/materials.json -o ${out}/tessellate_exr.exr)
relief_cli_test(bake_normal_no_object 1 "no object named 'nobody'"
                bake-normal scenes/showcase/wall.json -o ${out}/bake_normal_none.png --object nobody)
# The suite tool's own tests: a malformed suite is an error naming the file, and the HTML report is written.
relief_cli_test(regress_report 0 "1 cases: 1 passed, 0 failed"
                regress reference_images/suite.json --filter ^gltf_box$ --report ${CMAKE_CURRENT_BINARY_DIR}/regress_report)
relief_cli_test(regress_bad_suite 2 "bad_suite.json: case 'broken'.compare.metric: unknown metric 'psnr'"
                regress tests/bad_inputs/bad_suite.json)
relief_cli_test(regress_bad_override 2 "bad_suite_override.json: case 'negative_width'.render.width: expected an integer in \\[1, 32768\\], not -4"
                regress tests/bad_inputs/bad_suite_override.json)
relief_cli_test(regress_bad_name 2 "bad_suite_name.json: case '../../escaped'.name: a case name must be a non-empty file name, without '/'"
                regress tests/bad_inputs/bad_suite_name.json)
relief_cli_test(regress_bad_alpha 2 "bad_suite_alpha.json: case 'never_fails'.compare.alpha: expected a false-alarm rate in \\[1e-12, 0.5\\], not 0"
                regress tests/bad_inputs/bad_suite_alpha.json)
relief_cli_test(regress_bad_filter 2 "--filter \\(: Unmatched \\( or" regress reference_images/suite.json --filter "(")
# std::regex backtracked through this for minutes; glibc's POSIX matcher answers at once.
relief_cli_test(regress_filter_no_backtracking 2 "no case matches '\\(\\.\\*\\)\\*@' in tier quick"
                regress reference_images/suite.json --filter "(.*)*@")
set_tests_properties(cli.regress_filter_no_backtracking PROPERTIES TIMEOUT 30)
# A case that cannot run fails alone and names itself; the suite goes on (it stopped at the first).
relief_cli_test(regress_case_error 1 "no_reference +rmse +ERROR +cannot read image .*nothing.exr.*\n.*materials .*PASS.*\n2 cases: 1 passed, 1 failed"
                regress tests/bad_inputs/suite_one_broken.json)
# --quiet is "no output but errors": a case that cannot run still says so (it printed nothing, exit 1).
relief_cli_test(regress_quiet_shows_errors 1 "no_reference +rmse +ERROR +cannot read image"
                regress tests/bad_inputs/suite_one_broken.json --quiet)
add_test(NAME cli.tessellate_names COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tessellate_names_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.tessellate_obj COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tessellate_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.extension_case COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/extension_case_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.info_consistency COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/info_consistency_test.sh $<TARGET_FILE:relief> ${out})
relief_cli_test(regress_update_missing_folder 2 "nowhere/materials.exr: output folder does not exist"
                regress tests/bad_inputs/suite_update_nowhere.json --update)
relief_cli_test(regress_bad_version 2 "bad_suite_version.json: relief_suite: expected the suite format version 1"
                regress tests/bad_inputs/bad_suite_version.json)

# Start-up: the libraries linked first for the dynamic loader's sake (CMakeLists.txt) come first.
if(early_paths)
  add_test(NAME build.early_loaded_libraries
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/startup_order_test.sh $<TARGET_FILE:relief> ${early_paths})
endif()
add_test(NAME cli.outputs_over_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/outputs_over_inputs_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.full_disk COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/full_disk_test.sh $<TARGET_FILE:relief> ${out})
set_tests_properties(cli.full_disk PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME cli.sigint COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sigint_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.progress_region COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/progress_region_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.region_first COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/region_first_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.regress_suite COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/regress_suite_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.regress_update COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/regress_update_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.out_of_memory COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/out_of_memory_test.sh $<TARGET_FILE:relief> ${out})
# The bad-input corpus (tests/bad_inputs/expected.json): one test per file.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/expected.json bad_inputs)
string(JSON bad_count LENGTH "${bad_inputs}" cases)
math(EXPR bad_last "${bad_count} - 1")
foreach(i RANGE ${bad_last})
  string(JSON bad_file GET "${bad_inputs}" cases ${i} file)
  string(JSON bad_exit GET "${bad_inputs}" cases ${i} exit)
  string(JSON bad_message GET "${bad_inputs}" cases ${i} message)
  string(REGEX REPLACE "\\.[a-z]+$" "" bad_name "${bad_file}")
  # A failing run must leave no output at the path the test checks; a repaired input renders elsewhere.
  set(bad_output ${out}/bad.${bad_name}.exr)
  if(bad_exit EQUAL 0)
    set(bad_output ${out}/bad.${bad_name}.repaired.exr)
  endif()
  relief_cli_test(bad.${bad_name} ${bad_exit} "${bad_message}"
                  render tests/bad_inputs/${bad_file} -o ${bad_output} --spp 1 --width 32 --height 32)
endforeach()
add_test(NAME cli.empty_options COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/empty_options_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.tiles_merge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tiles_test.sh $<TARGET_FILE:relief> ${out})
add_test(NAME cli.output_files COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/output_files_test.sh $<TARGET_FILE:relief> ${out})
# The render's 16 channels need an EXR: a .png output is refused before rendering, not when writing.
relief_cli_test(render_png_output 1 "render_png_output.png: the render's 16 channels \\(beauty and AOVs\\) need an .exr file"
                render scenes/tests/materials.json -o ${out}/render_png_output.png --spp 1)
# The preview must not be the render's own file: written second, it replaced the 16-channel EXR.
relief_cli_test(png_is_output 1 "--png names the render's own output \\(-o\\)"
                render scenes/tests/materials.json -o ${out}/png_is_output.exr --png ${out}/png_is_output.exr --spp 1)
# Output kinds and outputs that are inputs, refused before any work (the -o file must not appear).
relief_cli_test(png_not_png 1 "png_not_png.txt: --png writes an 8-bit sRGB PNG preview: give it a .png file"
                render scenes/tests/materials.json -o ${out}/png_not_png.exr --png ${out}/png_not_png.txt --spp 1)
relief_cli_test(diff_out_not_exr 2 "diff_out_not_exr.png: --out writes the float image \\|A-B\\|: give it an .exr file"
                diff reference_images/boundary_uv.exr reference_images/boundary_uv.exr --out ${out}/diff_out_not_exr.png)
relief_cli_test(diff_out_is_input 2 "boundary_uv.exr: --out names image B"
                diff reference_images/materials.exr reference_images/boundary_uv.exr --out reference_images/boundary_uv.exr)
relief_cli_test(merge_onto_a_tile 2 "materials.exr: -o names one of the tiles"
                merge reference_images/materials.exr -o reference_images/materials.exr)
# merge's errors exit 2, and its message names no option of render's ("--png writes a preview").
relief_cli_test(merge_not_exr 2 "merge_not_exr.png: the render's 16 channels \\(beauty and AOVs\\) need an .exr file\n"
                merge reference_images/materials.exr -o ${out}/merge_not_exr.png)
relief_cli_test(merge_no_folder 2 "output folder does not exist"
                merge reference_images/materials.exr -o ${out}/no_such_folder/merged.exr)
relief_cli_test(uv_scale_past_float 0 "textures.t: a UV scale or offset past 2\\^24 \\(16777216\\)" info tests/scenes/overflowing_numbers.json)
relief_cli_test(emission_past_float 0 "materials.e.emission: emission past 1e30" info tests/scenes/overflowing_numbers.json)
relief_cli_test(opacity_under_opaque 0 "materials.m.opacity: ignored: \"alpha_mode\" is \"opaque\"" info tests/scenes/ignored_values.json)
relief_cli_test(spindle_torus 0 "objects\\[0\\].torus: minor_radius exceeds radius" info tests/scenes/ignored_values.json)
relief_cli_test(level_keyed_as_float 0 "48 triangles" info tests/scenes/level_keyed_as_float.json)
relief_cli_test(region_and_tile 2 "--region and --tile: give one"
                render scenes/tests/materials.json --region 0,0,10,10 --tile 0/2 -o ${out}/region_and_tile.exr)
# A vector displacement map that the detail mode in force does not use says so (it was dropped unseen).
relief_cli_test(vector_displacement_unused 0 "material 'stone' has a vector_displacement map, which only the displacement detail uses; the detail here is none"
                info scenes/tests/vector_displacement.json --detail bump)
relief_cli_test(output_under_a_file 1 "materials.exr/out.exr: reference_images/materials.exr is a file, not a folder"
                render scenes/tests/materials.json -o reference_images/materials.exr/out.exr --spp 1)
# Integer options say so (CLI::Range said "1e3 not in range 1 to 16777216").
relief_cli_test(spp_not_an_integer 2 "--spp: '1e3' is not an integer" render scenes/tests/materials.json --spp 1e3 -o ${out}/spp_not_an_integer.exr)
relief_cli_test(width_not_an_integer 2 "--width: '1.5' is not an integer" info scenes/tests/materials.json --width 1.5)
# One side of the film asked for: a glTF camera's aspectRatio (16:9) gives the other, as it gives both
# when neither is asked for (the other side came from the default film: 960x480).
relief_cli_test(gltf_width_keeps_camera_aspect 0 "gltf_wide_camera.gltf: 960x540," info tests/scenes/gltf_wide_camera.gltf --width 960)
relief_cli_test(gltf_height_keeps_camera_aspect 0 "gltf_wide_camera.gltf: 1920x1080," info tests/scenes/gltf_wide_camera.gltf --height 1080)
# A side the camera's shape gives is held within [1, 32768], and said with the size used (a tiny
# aspectRatio with --width 100 gave 100x32768 without a word, and the import's warning named a 1x32768 film).
relief_cli_test(gltf_clamped_film_side_warns 0
                "warning: .*gltf_thin_camera.gltf: cameras\\[0\\]\\.perspective\\.aspectRatio 1e-05 with --width 100 asks for a height of 1e\\+07 pixels, outside \\[1, 32768\\]; the film is 100x32768, not the camera's shape"
                info tests/scenes/gltf_thin_camera.gltf --width 100)
# info shows the camera's projection, its yfov or ortho_height, and its clip planes (a glTF camera's
# znear and zfar; camera.near_clip and camera.far_clip).
relief_cli_test(info_gltf_camera 0 "  camera: perspective, yfov 45\\.8366 degrees, near clip 0\\.1, far clip 100"
                info tests/scenes/gltf_thin_camera.gltf --width 64 --height 64)
relief_cli_test(info_orthographic_camera 0 "  camera: orthographic, ortho_height 3, near clip 0\\.5, far clip 4" info tests/scenes/far_clip.json)
relief_cli_test(info_default_camera_clips 0 "  camera: perspective, yfov [0-9.]+ degrees, near clip 0, far clip none" info scenes/tests/materials.json)
relief_cli_test(info_camera_json 0 "\"camera\": {[^}]*\"far_clip\": 4\\.0,[^}]*\"projection\": \"orthographic\"" info tests/scenes/far_clip.json --json)
relief_cli_test(far_clip_below_near 1 "far_clip_below_near\\.json: camera\\.far_clip: value 1 is not above near_clip \\(2\\)"
                render tests/bad_inputs/far_clip_below_near.json -o ${out}/far_clip_below_near.exr --quiet)
# CLI11's ranges let NaN through; number options refuse it, and thresholds below 0.
relief_cli_test(nan_dicing_rate 2 "--dicing-rate: NaN is not a number here" info scenes/tests/materials.json --dicing-rate nan)
relief_cli_test(diff_nan_threshold 2 "--fail: must be 0 or more" diff reference_images/boundary_uv.exr reference_images/boundary_uv.exr --fail nan)
relief_cli_test(diff_failpercent_without_fail 2 "--failpercent P counts the pixels whose error exceeds --fail T: give --fail too"
                diff reference_images/boundary_uv.exr reference_images/boundary_uv.exr --failpercent 5)
# A warn threshold above the fail threshold could never warn (what exceeds it fails): refused.
relief_cli_test(diff_warn_above_fail 2 "--warn 0\\.01 is above --fail 0\\.001: what exceeds the warn threshold fails first"
                diff reference_images/boundary_uv.exr reference_images/boundary_uv.exr --warn 0.01 --fail 0.001)
# An image that is a folder is named as one (OpenImageIO guessed from the name: "Not a PNG file").
file(MAKE_DIRECTORY ${out}/folder.png)
relief_cli_test(diff_of_a_folder 2 "folder\\.png: is a folder, not an image file" diff ${out}/folder.png reference_images/boundary_uv.exr)
relief_cli_test(merge_of_a_folder 2 "folder\\.png: is a folder, not an image file" merge ${out}/folder.png -o ${out}/merge_of_a_folder.exr)
relief_cli_test(diff_channel_twice 2 "--channels: R is given twice" diff reference_images/boundary_uv.exr reference_images/boundary_uv.exr --channels R,R)
relief_cli_test(diff_downsample_past_the_image 2 "--downsample 1024 is larger than the images"
                diff reference_images/boundary_uv.exr reference_images/boundary_uv.exr --downsample 1024)
relief_cli_test(bad_region 2 "--region 0,0,999,10: expected x0,y0,x1,y1 with 0 <= x0 < x1 <= 160"
                render scenes/tests/materials.json --region 0,0,999,10 -o ${out}/bad_region.exr)
# std::filesystem's errors name the path and the reason, not "filesystem error: status: ... [...]".
string(REPEAT "a" 300 long_name)
relief_cli_test(long_output_name 1 "/${long_name}.exr: File name too long"
                render scenes/tests/materials.json -o ${out}/${long_name}.exr --spp 1)
relief_cli_test(region_trailing 2 "--region 0,0,10,10,10: expected x0,y0,x1,y1"
                render scenes/tests/materials.json --region 0,0,10,10,10 -o ${out}/region_trailing.exr)
relief_cli_test(tile_trailing 2 "--tile 1/2junk: expected K/N"
                render scenes/tests/materials.json --tile 1/2junk -o ${out}/tile_trailing.exr)
# Numbers past an int's range are refused, not wrapped (sscanf's %d read 4294967306 as 10).
relief_cli_test(region_overflow 2 "--region 0,0,4294967306,10: expected x0,y0,x1,y1"
                render scenes/tests/materials.json --region 0,0,4294967306,10 -o ${out}/region_overflow.exr)
relief_cli_test(tile_overflow 2 "--tile 4294967297/4294967298: expected K/N"
                render scenes/tests/materials.json --tile 4294967297/4294967298 -o ${out}/tile_overflow.exr)
relief_cli_test(bench_runs 0 "bare Embree replay of the same rays" bench scenes/tests/emissive.json --spp 1)
relief_cli_test(bench_displacement 0 "tessellation [0-9.]+ s \\([0-9.]+ M triangles/s\\), displacement [0-9.]+ s of it \\([0-9]+ shader calls"
                bench scenes/showcase/wall.json --spp 1 --repeat 1 --min-seconds 0)
# --repeat runs and no more with --min-seconds 0; at most 10x --repeat when the stages stay short.
relief_cli_test(bench_exact_runs 0 "the fastest of 2 preparations and 2 renders" bench scenes/tests/emissive.json --spp 1
                --repeat 2 --min-seconds 0)
# A long scene path: the table keeps its last line (a fixed 512-byte buffer once cut it off).
relief_cli_test(bench_long_path 0 "emissive.json: .*peak memory [0-9]+ MiB \\(this scene's\\), meshes [0-9]+ bytes per triangle"
                bench scenes/tests/./././././././././././././././././././././././././././././emissive.json --spp 1
                --repeat 1 --min-seconds 0)
# --scaling prints the three tables of docs/performance.md as it writes them.
relief_cli_test(bench_scaling 0 "\\| 960x720 \\| 8 \\| 5\\.53 M \\| [0-9]+ \\| [0-9.]+ s .*\\| 0\\.25 px \\| [0-9]+ \\| [0-9.]+ s .*\\| `spot_quadrangulated\\.obj` \\| 2928 \\| [0-9]+ \\| [0-9.]+ s \\| [0-9.]+ MiB \\| [0-9]+ \\|.*\\| `spot_quadrangulated\\.obj refined once` \\| 11712 \\|"
                bench --scaling ${out}/performance.md --repeat 1)
# On one thread the one-thread runs would repeat the timed ones: none are made, no scaling is shown.
relief_cli_test(bench_one_thread 0 "emissive.json: 128x96, 1 spp, 1 thread, times the fastest of 1 preparation and 1 render\n.*  1 thread: no scaling to measure\n"
                bench scenes/tests/emissive.json --spp 1 --threads 1 --repeat 1 --min-seconds 0)
# The scaling tables have their own scene: scenes given with --scaling are an error, not ignored.
relief_cli_test(bench_scaling_takes_no_scenes 2 "scenes excludes --scaling"
                bench --scaling ${out}/never.md scenes/tests/emissive.json)
# Outputs and default scenes are checked before any measuring.
relief_cli_test(bench_json_output_folder 1 "nowhere/bench.json: output folder does not exist"
                bench scenes/tests/emissive.json --json ${out}/nowhere/bench.json)
set(cli_working_dir ${out})
relief_cli_test(bench_default_scenes_elsewhere 1 "scenes/default.json: file not found \\(the default scenes are the repository's: run relief bench from the repository's root"
                bench)
unset(cli_working_dir)
relief_cli_test(bench_short_stages_run_on 0 "the fastest of 10 preparations and 10 renders" bench scenes/tests/emissive.json
                --spp 1 --repeat 1 --min-seconds 1000)
add_test(NAME cli.frames COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/frames_test.sh $<TARGET_FILE:relief> ${out})
relief_cli_test(bad_frames 2 "--frames 9..3: expected A..B"
                render scenes/tests/turntable.json --frames 9..3 -o ${out}/bad_frames.exr)
# A one-node Slurm cluster on localhost (munged, slurmctld, slurmd): 4 tile tasks + merge, resume,
# frames; fails when the cluster cannot start.
add_test(NAME cli.slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:relief> ${out})
set_tests_properties(cli.slurm PROPERTIES TIMEOUT 300)
