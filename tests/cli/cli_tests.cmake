# Command-line tests: exit codes, messages and "no partial output" for the
# happy paths and for every error case. Run in the fixtures folder.
set(SHAPES ${PROJECT_SOURCE_DIR}/testdata/blender/shapes.exr)
set(WIDE ${PROJECT_SOURCE_DIR}/testdata/blender/wide.exr)

# Happy paths on the Blender renders and on every synthetic layout.
cli_test(blender_shapes_png 0 "wrote shapes.png" ${SHAPES} -o shapes.png)
cli_test(blender_wide_exr 0 "wrote wide.exr" ${WIDE} -o wide.exr --masks)
cli_test(blender_keep_layers 0 "wrote kept.exr" ${SHAPES} -o kept.exr
         --keep-layers --masks --data-type float)
foreach(layout blender multipart blender4 arnold generic tiled_half overscan)
  cli_test(layout_${layout} 0 "wrote out_${layout}.exr"
           sphere_${layout}.exr -o out_${layout}.exr)
endforeach()
foreach(tiny 1x1 1xN Nx1)
  cli_test(tiny_${tiny} 0 "wrote out_${tiny}.png" ONE_COLOUR tiny_${tiny}.exr
           -o out_${tiny}.png)
endforeach()
cli_test(nan_inf 0 "wrote out_nan.exr" nan_inf.exr -o out_nan.exr)
cli_test(flat_beauty 0 "wrote beauty.png" beauty_only.exr --passes flat
         --set flat.base=beauty -o beauty.png)
cli_test(jpeg_and_tiff 0 "wrote out.jpg" ${SHAPES} -o out.jpg)
cli_test(tiff 0 "wrote out.tif" ${SHAPES} -o out.tif)

# Listings.
# The versions CMake found, dots escaped, in --version's order.
set(version_regex "comicpass [0-9.]+")
foreach(dep ${COMICPASS_DEP_VERSIONS})
  string(REPLACE "." "\\." dep "${dep}")
  string(APPEND version_regex ".*${dep}")
endforeach()
cli_test(version 0 "${version_regex}"
         --version)
cli_test(list_params 0 "flat\\.base +choice +albedo +albedo \\| beauty" --list-params)
cli_test(list_aovs_blender 0
         "renderer: blender \\(auto-detected: from the header: attribute .BlenderMultiChannel.\\).*normal +ViewLayer\\.Normal\\.X, ViewLayer\\.Normal\\.Y, ViewLayer\\.Normal\\.Z +\\[world space\\].*ViewLayer\\.Freestyle"
         --list-aovs ${SHAPES})
cli_test(list_aovs_arnold 0 "renderer: arnold \\(auto-detected: from the layer names.*object_id +ID"
         --list-aovs sphere_arnold.exr)
cli_test(list_aovs_user_named_cryptomatte 0
         "object_id +special_chars00\\.red +\\(Cryptomatte 'special_chars', rank-0 ID: the file has no index pass, and no Cryptomatte named for objects"
         --list-aovs ${PROJECT_SOURCE_DIR}/testdata/external/crypto_special_chars.exr)
cli_test(list_aovs_forced 0 "renderer: generic \\(forced by --renderer\\)"
         --list-aovs --renderer generic sphere_generic.exr)
cli_test(list_params_outline 0 "outline\\.kernel +choice +circle +square \\| circle" --list-params)
cli_test(look_paper 0 "wrote paper.png" ${SHAPES} --look paper -o paper.png)
# Repeatable options take one value each, wherever they stand (oiiotool
# order: options before the input).
cli_test(options_before_input 0 "wrote before.png" --look paper
         --aov albedo=ViewLayer.DiffCol --set outline.radius=2 ${SHAPES} -o before.png)
cli_test(outline_only_masks 0 "wrote lines.exr" ${WIDE} --passes outline --masks -o lines.exr)
cli_test(outline_bad_range 2 "outline\\.max_distance \\(0\\.01\\) is below outline\\.min_distance"
         ${SHAPES} --set outline.max_distance=0.01 -o o30.png)
cli_test(help 0 "^comicpass: comic-book frames.*-o, --output FILE +Output image.*--no-sync.*Passes:.*outline +ink lines.*Parameters: comicpass --list-params, or man comicpass\\..*Exit codes" --help)
# --help fits 80 columns.
add_test(NAME cli.help_fits_80_columns
         COMMAND bash -c "$<TARGET_FILE:comicpass> --help | awk 'length($0) > 80 { print; bad = 1 } END { exit bad }'")

# Input errors: exit 1, the file named, no output left behind.
cli_test(missing_file 1 "comicpass: nope\\.exr: no such file"
         NO_OUTPUT o1.png nope.exr -o o1.png)
cli_test(directory 1 "comicpass: a_directory\\.exr: is a directory"
         NO_OUTPUT o2.png a_directory.exr -o o2.png)
cli_test(empty_file 1 "comicpass: empty\\.exr: the file is empty \\(0 bytes\\)"
         NO_OUTPUT o3.png empty.exr -o o3.png)
cli_test(magic_only 1 "comicpass: magic_only\\.exr: not a readable OpenEXR file"
         NO_OUTPUT o4.png magic_only.exr -o o4.png)
cli_test(header_truncated 1 "comicpass: header_truncated\\.exr: (not a readable OpenEXR file|damaged EXR header: attribute 'channels' \\(chlist\\) claims 1154 bytes, but only 32 bytes of the file are left)"
         NO_OUTPUT o5.png header_truncated.exr -o o5.png)
cli_test(pixels_truncated 1 "comicpass: pixels_truncated\\.exr: could not decode rows"
         NO_OUTPUT o6.png pixels_truncated.exr -o o6.png)
cli_test(png_named_exr 1 "comicpass: png_named\\.exr: not an OpenEXR file: expected the EXR magic number 76 2f 31 01, found 89 50 4e 47 \\(a PNG image\\)"
         NO_OUTPUT o7.png png_named.exr -o o7.png)
cli_test(random_bytes 1 "comicpass: random\\.exr: not an OpenEXR file"
         NO_OUTPUT o8.png random.exr -o o8.png)
cli_test(deep 1 "comicpass: deep\\.exr: part 0 is a deep EXR"
         NO_OUTPUT o9.png deep.exr -o o9.png)
cli_test(missing_role 1
         "comicpass: no_albedo\\.exr: missing 1 AOV for renderer preset 'blender'.*albedo \\(needed by flat\\): looked for DiffCol, Diffuse Color.*Passes > Light > Diffuse > Color.*the file has layers: ViewLayer\\.Normal, ViewLayer\\.Position"
         NO_OUTPUT o10.png no_albedo.exr -o o10.png)
cli_test(beauty_only 1 "comicpass: beauty_only\\.exr: missing 3 AOVs.*albedo \\(needed by flat\\).*normal \\(needed by shade, dots\\).*position \\(needed by dots, outline\\)"
         NO_OUTPUT o11.png beauty_only.exr -o o11.png)
cli_test(normal_2ch 0 "normal +- +\\(not found: layer 'ViewLayer\\.Normal' has 2 channels \\(X, Y\\); normal needs 3\\)"
         normal_2ch.exr --list-aovs)
cli_test(max_pixels 1 "claims a data window of 320x180 = 57600 pixels, more than the limit of 1000"
         NO_OUTPUT o13.png ${SHAPES} --max-pixels 1000 -o o13.png)

# Usage errors: exit 2.
# An option whose value is missing is named, not the word after it.
cli_test(missing_value_pair 2
         "comicpass: --set-for: SELECTOR KEY=VALUE is missing: found the option -o where SELECTOR KEY=VALUE was expected"
         NO_OUTPUT mv1.png ${SHAPES} --set-for object:ring -o mv1.png)
cli_test(missing_value_one 2
         "comicpass: --look: NAME\\|FILE is missing: found the option --set where NAME\\|FILE was expected"
         NO_OUTPUT mv2.png ${SHAPES} --look --set outline.radius=2 -o mv2.png)
cli_test(missing_value_long_form 2 "--threads: N is missing: found the option --output"
         NO_OUTPUT mv3.png ${SHAPES} --threads --output=mv3.png)
cli_test(jpeg_sixteen_bits 2 "comicpass: -o o16.jpg: JPEG holds 8 bits per sample; found --bits 16"
         NO_OUTPUT o16.jpg ${SHAPES} --bits 16 -o o16.jpg)
cli_test(png_sixteen_bits 0 "wrote o16.png" ${SHAPES} --bits 16 -o o16.png)
cli_test(jpeg_quality_range 2 "comicpass: --quality 101: expected a whole number from 1 to 100"
         NO_OUTPUT oq.jpg ${SHAPES} --quality 101 -o oq.jpg)
cli_test(bad_param 2 "comicpass: --set flat\\.bse=beauty: 'flat\\.bse' is not a parameter \\(did you mean 'flat\\.base'\\?\\)"
         NO_OUTPUT o20.png ${SHAPES} --set flat.bse=beauty -o o20.png)
cli_test(bad_choice 2 "bad value 'matte' for flat\\.base \\(choice\\).*expected albedo \\| beauty"
         NO_OUTPUT o21.png ${SHAPES} --set flat.base=matte -o o21.png)
cli_test(bad_pass 2 "unknown pass 'flta' \\(did you mean 'flat'\\?\\)"
         NO_OUTPUT o22.png ${SHAPES} --passes flta -o o22.png)
cli_test(bad_extension 2 "unsupported output extension '\\.bmp'"
         NO_OUTPUT o23.bmp ${SHAPES} -o o23.bmp)
cli_test(bad_renderer 2 "unknown renderer 'maya'( \\(did you mean '[a-z]+'\\?\\))?; expected one of: blender, arnold"
         ${SHAPES} --renderer maya --list-aovs)
cli_test(bad_aov_role 2 "--aov colour=X: unknown role 'colour'"
         ${SHAPES} --aov colour=X -o o24.png)
cli_test(bad_look 2 "--look nosuch: no such file, and not a built-in look; expected a TOML file or one of: comic, paper, print"
         ${SHAPES} --look nosuch -o o25.png)
cli_test(no_output 2 "no output given" ${SHAPES})
cli_test(unknown_flag 2 "comicpass: .*--bogus" ${SHAPES} --bogus)
cli_test(output_is_input 2 "is the input file; comicpass never writes over its input"
         sphere_blender.exr -o sphere_blender.exr)
cli_test(masks_need_exr 2 "-o o[0-9]*\\.png: keeping the input's layers and adding masks need an EXR output"
         NO_OUTPUT o26.png ${SHAPES} --masks -o o26.png)

# Output errors.
cli_test(missing_folder 1 "the output folder 'no/such' does not exist"
         ${SHAPES} -o no/such/out.png)
cli_test(unwritable_folder 1 "comicpass: /proc/comicpass_test\\.png: cannot create a file in /proc: No such file or directory"
         ${SHAPES} -o /proc/comicpass_test.png)

# Bad look files report file:line.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_look.toml "# a look\n[flat]\nbase = \"albedo\"\nbsae = \"beauty\"\n")
cli_test(look_file_line 2 "bad_look\\.toml:4: 'flat\\.bsae' is not a parameter \\(did you mean 'flat\\.base'\\?\\)"
         ${SHAPES} --look ${CMAKE_CURRENT_BINARY_DIR}/bad_look.toml -o o27.png)

# EXR compressions by oiiotool's names, checked before any frame is made.
cli_test(compression_unknown 2
         "--compression lzw: unknown EXR compression 'lzw'; expected one of: none, rle, zips, zip, piz"
         NO_OUTPUT o_lzw.exr ${SHAPES} --compression lzw -o o_lzw.exr)
cli_test(compression_bad_level 2
         "--compression zip:12: expected a level 1-9 after zip or zips .*found '12' after zip"
         NO_OUTPUT o_zip12.exr ${SHAPES} --compression zip:12 -o o_zip12.exr)
cli_test(compression_level 0 "wrote o_zip9.exr" ${SHAPES} --compression zip:9 -o o_zip9.exr)
cli_test(compression_dwa_quality 0 "wrote o_dwaa.exr" ${SHAPES} --compression dwaa:45 -o o_dwaa.exr)

# Pipes: stdin to stdout gives the same image as files.
add_test(NAME cli.pipe COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/pipe.sh
         $<TARGET_FILE:comicpass> ${SHAPES})
set_tests_properties(cli.pipe PROPERTIES FIXTURES_REQUIRED cli_files
                     WORKING_DIRECTORY ${FIXTURES})
add_test(NAME cli.resized_index_passes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/resized_ids.sh
                 $<TARGET_FILE:comicpass> ${SHAPES})
set_tests_properties(cli.resized_index_passes PROPERTIES TIMEOUT 300)
add_test(NAME cli.display_module_on_demand
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/module.sh
                 $<TARGET_FILE:comicpass> ${SHAPES})
set_tests_properties(cli.display_module_on_demand PROPERTIES
                     FIXTURES_REQUIRED cli_files WORKING_DIRECTORY ${FIXTURES})
foreach(case "empty_stdin|/dev/null|standard input is empty"
             "stdin_truncated|pixels_truncated.exr|<stdin>: could not decode rows")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 file)
  list(GET parts 2 regex)
  add_test(NAME cli.${name}
           COMMAND bash ${CLI_CHECK} 1 "${regex}" "${FIXTURES}/${name}.exr"
                   bash -c "$<TARGET_FILE:comicpass> - -o ${name}.exr < ${file}")
  set_tests_properties(cli.${name} PROPERTIES FIXTURES_REQUIRED cli_files
                       WORKING_DIRECTORY ${FIXTURES})
endforeach()

# The man page is generated from the same tables as --help.
add_test(NAME cli.man_page_current
         COMMAND bash -c "diff -u ${PROJECT_SOURCE_DIR}/man/comicpass.1 <($<TARGET_FILE:comicpass> --print-man) && echo man page is current")

# Golden images: every look on both Blender scenes, at the looks' pixel
# sizes (the 180-line frames as if they were the reference height), and
# the comic look as a proxy of a 1080-line frame (pixel sizes scaled by
# 1/6: sub-pixel lines, fine hatching). Tolerance: a pixel fails when a
# channel differs by more than 2/255; the test fails when more than 0.1% of
# pixels fail (float summation order may differ across compilers, never
# across thread counts).
function(golden_test name scene)
  list(JOIN ARGN " " args)
  add_test(NAME cli.golden_${name}
           COMMAND bash -c "$<TARGET_FILE:comicpass> -q ${PROJECT_SOURCE_DIR}/testdata/blender/${scene}.exr ${args} -o golden_${name}.png && idiff -fail 0.008 -failpercent 0.1 -warn 0.004 ${PROJECT_SOURCE_DIR}/testdata/golden/${name}.png golden_${name}.png")
  set_tests_properties(cli.golden_${name} PROPERTIES
                       FIXTURES_REQUIRED cli_files WORKING_DIRECTORY ${FIXTURES})
endfunction()
foreach(scene shapes wide)
  foreach(look paper comic print)
    golden_test(${scene}_${look} ${scene} --look ${look} --set size.mode=pixels)
  endforeach()
endforeach()
golden_test(shapes_comic_proxy shapes --look comic)

# Colour management.
add_test(NAME cli.ocio_embedded_config_valid
         COMMAND bash -c "$<TARGET_FILE:comicpass> --print-ocio-config > embedded.ocio && ociocheck --iconfig embedded.ocio")
set_tests_properties(cli.ocio_embedded_config_valid PROPERTIES
                     PASS_REGULAR_EXPRESSION "Validation[^\n]*\n *passed"
                     FIXTURES_REQUIRED cli_files WORKING_DIRECTORY ${FIXTURES})
foreach(which embedded blender)
  add_test(NAME cli.ocio_crosscheck_${which}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/ocio_crosscheck.sh
                   $<TARGET_FILE:comicpass> ${SHAPES} ${which})
  set_tests_properties(cli.ocio_crosscheck_${which} PROPERTIES SKIP_RETURN_CODE 77
                       ENVIRONMENT "OCIO=")
endforeach()
cli_test(list_colorspaces 0 "config: the embedded comicpass default config.*Linear Rec\\.709 \\(sRGB\\).*ACES2065-1.*ACEScg.*Raw +\\[data\\].*scene_linear +Linear Rec\\.709 \\(sRGB\\).*sRGB - Display: Standard, Raw.*Rec\\.1886 / Rec\\.709 - Display: Standard, Raw"
         --list-colorspaces)
cli_test(bad_colorspace 2 "--colorspace albedo=Bogus: no such colour space or role in the OCIO config; expected one of: .*ACEScg"
         NO_OUTPUT o40.png ${SHAPES} --colorspace albedo=Bogus -o o40.png)
cli_test(data_role_colorspace 2 "'normal' is not a colour role \\(data passes are never colour converted\\)"
         ${SHAPES} --colorspace normal=ACEScg -o o41.png)
cli_test(bad_display 2 "--display Cinema: no such display in the OCIO config; expected one of: sRGB - Display, Rec\\.1886 / Rec\\.709 - Display"
         ${SHAPES} --display Cinema -o o42.png)
cli_test(bad_view 2 "--view Filmic: no such view for display 'sRGB - Display'; expected one of: Standard, Raw"
         ${SHAPES} --view Filmic -o o43.png)
cli_test(bad_ocio_look 2 "--ocio-look Sepia: no such look in the OCIO config; expected one of: Ink Contrast"
         ${SHAPES} --ocio-look Sepia -o o44.png)
cli_test(bad_ocio_config 2 "--ocio-config nope\\.ocio: not a usable OpenColorIO config"
         ${SHAPES} --ocio-config nope.ocio -o o45.png)
cli_test(ocio_look_and_rec1886 0 "wrote look\\.png" ${SHAPES} --ocio-look "Ink Contrast"
         --display "Rec.1886 / Rec.709 - Display" -o look.png)
cli_test(output_space_acescg 0 "wrote acescg\\.exr" ${SHAPES} --output-space ACEScg -o acescg.exr)

# Positions past any frame's (a fuzzed file): brushed strokes' pressure
# reads no noise there (UBSan saw the noise's lattice overflow an int).
cli_test(brushed_hostile_positions 0 "wrote o63\\.png" ONE_COLOUR
         ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/brushed-pressure-noise-out-of-range.exr
         --set outline.style=strokes -o o63.png)

# SVG and PDF: librsvg, poppler and libxml2 read what is written.
add_test(NAME cli.vector_outputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/vector.sh
                 $<TARGET_FILE:comicpass> ${SHAPES} ${WIDE})
set_tests_properties(cli.vector_outputs PROPERTIES
                     ENVIRONMENT "${COMICPASS_TEST_ENV}")

# Sequences and farms.
add_test(NAME cli.sequence_resume_and_signals
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/sequence.sh
                 $<TARGET_FILE:comicpass> ${SHAPES} ${WIDE})
find_program(NODE_EXECUTABLE NAMES node nodejs)
if(NODE_EXECUTABLE)
  add_test(NAME farm.flamenco_job_compiler
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/farm/test_flamenco.js
                   ${PROJECT_SOURCE_DIR}/farm/comicpass.js)
else()
  message(STATUS "node not found: the Flamenco job compiler test is skipped")
endif()
file(MAKE_DIRECTORY ${FIXTURES}/seq)
foreach(f 1 2 3 5)
  file(COPY_FILE ${PROJECT_SOURCE_DIR}/testdata/blender/shapes.exr ${FIXTURES}/seq/s.000${f}.exr)
endforeach()
cli_test(seq_missing_frames 1 "seq/s\\.####\\.exr: 2 of 6 requested frames are missing: 4, 6 \\(nothing was rendered"
         NO_OUTPUT seq/c.0001.png "seq/s.####.exr" --frames 1-6 -o "seq/c.####.png")
cli_test(seq_keep_going 1 "seq/s\\.0004\\.exr: no such file.*6 frames: 4 done, 0 skipped, 2 failed \\(frames 4, 6\\)"
         "seq/s.####.exr" --frames 1-6 --keep-going -o "seq/k.####.png")
cli_test(seq_clamp 0 "1 frame: 1 done, 0 skipped, 0 failed"
         "seq/s.#.exr" --frames 5-9 --frames-clamp -o seq/cl.%04d.png)
cli_test(seq_step_and_reverse 0 "\\[1/2\\] frame 5.*\\[2/2\\] frame 1"
         seq/s.@@@@.exr --frames 5-1x4 --jobs 1 -o "seq/r.####.exr")
cli_test(seq_range_in_pattern 0 "3 frames: 3 done" "seq/s.1-3#.exr" -o "seq/p.####.png")
cli_test(seq_scan_disk 0 "4 frames: 4 done" "seq/s.####.exr" -o "seq/d.####.png")
cli_test(seq_output_needs_token 2 "the input is a sequence \\(seq/s\\.####\\.exr\\), so the output needs a frame token"
         "seq/s.####.exr" -o seq/one.png)
cli_test(seq_bad_frames 2 "--frames 1-x: not a frame list; expected forms such as 1-100, 1-100x2, 1,5,10-20 or 100-1"
         "seq/s.####.exr" --frames 1-x -o "seq/b.####.png")
cli_test(seq_to_stdout 2 "a sequence cannot be written to stdout" "seq/s.####.exr" -o -)

# More of the bad-input corpus (the fixtures come from make_fixtures.cpp).
cli_test(jpeg_named_exr 1 "comicpass: jpeg_named\\.exr: not an OpenEXR file: expected the EXR magic number 76 2f 31 01, found ff d8 ff e0 \\(a JPEG image\\)"
         NO_OUTPUT o50.png jpeg_named.exr -o o50.png)
cli_test(mismatched_parts 1 "comicpass: mismatched_parts\\.exr: parts [0-9] and [0-9] have different data windows \\(32x24\\+0\\+0 and 64x48\\+0\\+0\\)"
         NO_OUTPUT o51.png mismatched_parts.exr --passes flat,outline -o o51.png)
cli_test(huge_window 1 "comicpass: huge_window\\.exr: (not a readable OpenEXR file|part 0 claims a data window)"
         NO_OUTPUT o52.png huge_window.exr -o o52.png)
cli_test(inverted_window 1 "comicpass: inverted_window\\.exr: not a readable OpenEXR file.*Invalid data window"
         NO_OUTPUT o53.png inverted_window.exr -o o53.png)
cli_test(mipmapped 0 "wrote out_mip\\.png" mipmapped.exr --passes flat -o out_mip.png)
cli_test(crop_window 0 "wrote out_crop\\.exr" sphere_crop.exr -o out_crop.exr)
cli_test(luma_chroma 1 "comicpass: luma_chroma\\.exr: missing 3 AOVs.*the file has layers: <root>"
         NO_OUTPUT o54.png luma_chroma.exr -o o54.png)
cli_test(damaged_attribute_size 1 "damaged EXR header: attribute 'dataWindow' \\(box2i\\) declares 21 bytes; expected 16"
         NO_OUTPUT o55.png ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/huge-attribute-size.exr -o o55.png)
add_test(NAME cli.unreadable_file
         COMMAND bash -c "if [ $(id -u) = 0 ]; then echo 'SKIP: root reads any file'; exit 77; fi; cp ${SHAPES} locked.exr && chmod 000 locked.exr && bash ${CLI_CHECK} 1 'comicpass: locked\\.exr: cannot be opened for reading: Permission denied' o56.png $<TARGET_FILE:comicpass> locked.exr -o o56.png")
set_tests_properties(cli.unreadable_file PROPERTIES SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED cli_files WORKING_DIRECTORY ${FIXTURES})
add_test(NAME cli.stdin_closed_mid_file
         COMMAND bash ${CLI_CHECK} 1 "<stdin>: (could not decode rows|not a readable OpenEXR file)" o57.exr
                 bash -c "head -c 150000 ${SHAPES} | $<TARGET_FILE:comicpass> - -o o57.exr")
set_tests_properties(cli.stdin_closed_mid_file PROPERTIES FIXTURES_REQUIRED cli_files
                     WORKING_DIRECTORY ${FIXTURES})

# Worst cases stay linear in pixels x taps: the widest kernel with every
# edge source, distortion and the halftone, under a time limit.
add_test(NAME cli.worst_case_time
         COMMAND timeout 120 $<TARGET_FILE:comicpass> -q ${WIDE} --set outline.radius=32
                 --set outline.distortion=8 --set outline.material_weight=1
                 --passes flat,shade,dots,halftone,outline --set shade.bands=16
                 -o worst.exr)
set_tests_properties(cli.worst_case_time PROPERTIES FIXTURES_REQUIRED cli_files
                     WORKING_DIRECTORY ${FIXTURES})

# Determinism: every look, 1, 2 and 7 threads, bit for bit.
foreach(scene shapes wide)
  add_test(NAME cli.determinism_${scene}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/determinism.sh
                   $<TARGET_FILE:comicpass> ${PROJECT_SOURCE_DIR}/testdata/blender/${scene}.exr)
endforeach()

# Streaming in strips: the same bytes as the whole frame, on every layout.
add_test(NAME cli.strips_match_whole_frame
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/strips.sh $<TARGET_FILE:comicpass>
                 ${FIXTURES} ${PROJECT_SOURCE_DIR}/testdata/blender/shapes.exr)
set_tests_properties(cli.strips_match_whole_frame PROPERTIES FIXTURES_REQUIRED cli_files)

# The Blender helper (needs Blender; skipped without it).
add_test(NAME cli.blender_helper
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/blender_helper.sh
                 $<TARGET_FILE:comicpass> ${PROJECT_SOURCE_DIR}/testdata/blender/enable_passes.py)
set_tests_properties(cli.blender_helper PROPERTIES SKIP_RETURN_CODE 77)

# The parameter reference (docs/PARAMETERS.md) is generated from the one
# table.
add_test(NAME docs.params_current
         COMMAND bash -c "diff -u <(sed -n '/<!-- params -->/,/<!-- \\/params -->/p' ${PROJECT_SOURCE_DIR}/docs/PARAMETERS.md | grep '^|') <($<TARGET_FILE:comicpass> --print-params-markdown) && echo docs/PARAMETERS.md is current")
# A fuzzer's slow unit: a 655424x48 data window with a damaged display
# window attribute; refused quickly and clearly, with no output.
cli_test(fuzz_wide_window 1 "slow-wide-data-window\\.exr: missing 1 AOV.*diffuse_albedo.*has 2 channels"
         NO_OUTPUT o59.png ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/slow-wide-data-window.exr -o o59.png)
cli_test(bad_pixel_type 1 "bad-pixel-type\\.exr: not a readable OpenEXR file \\(the header is damaged or truncated\\): 'channels' attribute not found"
         NO_OUTPUT o58.png ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/bad-pixel-type.exr -o o58.png)
# A fuzzer's crash: a channel list whose entries run past the size its
# attribute declares, hiding a pixel type of 3 (OpenImageIO 2.4 aborted on
# it). OpenEXR Core, the one parser, reads the list by its size and refuses
# it. (The fuzzer's file also had attributes twice; they were cut out.)
cli_test(bad_pixel_type_past_list 1 "pixel-type-past-list-size\\.exr: not a readable OpenEXR file \\(the header is damaged or truncated\\): 'channels' attribute not found"
         NO_OUTPUT o60.png ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/pixel-type-past-list-size.exr -o o60.png)
# A fuzzer's crash: a 'compression' attribute declaring 1281 bytes, which
# OpenEXR's C++ library reads as one byte (none) and its Core library
# refuses; read as uncompressed, the file's short DWAA tiles were read past
# the end of the bytes from stdin. Refused from a file and from stdin.
cli_test(misdeclared_fixed_size 1 "fixed-size-attribute-misdeclared\\.exr: damaged EXR header: attribute 'compression' \\(compression\\) declares 1281 bytes; expected 1"
         NO_OUTPUT o61.exr ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fixed-size-attribute-misdeclared.exr -o o61.exr)
add_test(NAME cli.misdeclared_fixed_size_stdin
         COMMAND bash ${CLI_CHECK} 1 "<stdin>: damaged EXR header: attribute 'compression' \\(compression\\) declares 1281 bytes" o62.exr
                 bash -c "$<TARGET_FILE:comicpass> - -o o62.exr < ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fixed-size-attribute-misdeclared.exr")
set_tests_properties(cli.misdeclared_fixed_size_stdin PROPERTIES FIXTURES_REQUIRED cli_files
                     WORKING_DIRECTORY ${FIXTURES})

# Files nobody on the team made (testdata/external, see its README): each
# gives a comic frame or a clear exit-1 message naming what to enable.
set(EXT ${PROJECT_SOURCE_DIR}/testdata/external)
# Photographs and test images: no G-buffer, so the default look asks for
# the passes in generic terms (no renderer is named by them); the flat pass
# over the beauty makes a frame of any of them.
foreach(name Beachball_singlepart.0001 DisplayWindow_t16
        LuminanceChroma_Flowers ScanLines_Carrots TestImages_AllHalfValues
        TestImages_BrightRingsNanInf gaffer_deepFloatPoints
        gaffer_channelTestMultiViewSinglePart Beachball_multipart.0001
        MultiView_Adjuster gaffer_channelTestMultiViewPartPerView)
  cli_test(external_${name}_needs_passes 1
           "comicpass: .*${name}\\.exr: missing [0-9] AOVs for renderer preset 'generic'.*to fix: write an AOV named"
           NO_OUTPUT ext_${name}.png ${EXT}/${name}.exr -o ext_${name}.png)
  # Gaffer's channel tests are one colour by design.
  set(one_colour)
  if(name MATCHES "^gaffer_channelTest")
    set(one_colour ONE_COLOUR)
  endif()
  cli_test(external_${name}_flat 0 "wrote ext_${name}_flat.png" ${one_colour}
           ${EXT}/${name}.exr --passes flat --set flat.base=beauty
           -o ext_${name}_flat.png)
endforeach()
# Layers kept from a part-per-view file: its part "right" and the right
# view's frame both want the name (the kept part becomes right_input).
cli_test(external_part_per_view_keep_layers 0 "wrote ext_ppv_keep.exr" ONE_COLOUR
         ${EXT}/gaffer_channelTestMultiViewPartPerView.exr --passes flat
         --set flat.base=beauty --keep-layers -o ext_ppv_keep.exr)
cli_test(external_beachball_outline 0 "wrote ext_beachball_outline.png"
         ${EXT}/Beachball_singlepart.0001.exr --passes flat,outline
         --set flat.base=beauty -o ext_beachball_outline.png)
cli_test(external_luminance_chroma_listed 0
         "<root> +R, G, B \\(half\\)"
         --list-aovs ${EXT}/LuminanceChroma_Flowers.exr)
cli_test(external_deep 1
         "v2_LowResLeftView_Balls\\.exr: part 0 is a deep EXR.*oiiotool --flatten"
         NO_OUTPUT ext_deep.png ${EXT}/v2_LowResLeftView_Balls.exr -o ext_deep.png)
cli_test(external_deep_listed 0
         "<root>( \\[left\\])? +R, G, B, A \\(half\\), Z \\(float\\).*note: part 0 is deep"
         --list-aovs ${EXT}/v2_LowResLeftView_Balls.exr)
# Renderers named by their headers, their advice in the message.
foreach(name capi_arnold_three_crypto crypto_multichannel
        crypto_sidecar_manifest crypto_special_chars gaffer_arnoldCombinedID)
  cli_test(external_${name} 1
           "comicpass: .*${name}\\.exr: missing [0-9] AOVs for renderer preset 'arnold'.*add the Arnold AOV"
           NO_OUTPUT ext_${name}.png ${EXT}/${name}.exr -o ext_${name}.png)
endforeach()
foreach(name capi_karma_cpu_solaris_one_crypto
        capi_karma_cpu_solaris_one_crypto_16bit)
  cli_test(external_${name} 1
           "comicpass: .*${name}\\.exr: missing [0-9] AOVs for renderer preset 'karma'.*add the Karma AOV"
           NO_OUTPUT ext_${name}.png ${EXT}/${name}.exr -o ext_${name}.png)
endforeach()
cli_test(external_karma_detected 0
         "renderer: karma \\(auto-detected: from the header: attribute 'render(Time|Memory)_s'\\)"
         --list-aovs ${EXT}/capi_karma_cpu_solaris_one_crypto.exr)
# Multi-view files: every view, one part each; a file per view with %V.
cli_test(external_views_listed 0
         "views: right \\(default\\), left; mapped: right.*<root> \\[left\\] +R, G, B, A, Z"
         --list-aovs ${EXT}/Beachball_singlepart.0001.exr)
cli_test(external_view_unknown 2
         "--views center: .*Beachball_singlepart\\.0001\\.exr: has no view 'center'; expected one of: right, left"
         NO_OUTPUT ext_view_unknown.png ${EXT}/Beachball_singlepart.0001.exr
         --passes flat --set flat.base=beauty --views center
         -o ext_view_unknown.png)
cli_test(stereo_per_view_files 0 "wrote stereo_left\\.png, stereo_right\\.png"
         ${PROJECT_SOURCE_DIR}/testdata/blender/shapes_stereo.exr
         -o stereo_%V.png)
cli_test(stereo_view_named_twice 2
         "--views left,right,left: view 'left' is named twice; expected each view once"
         NO_OUTPUT stereo_twice.exr
         ${PROJECT_SOURCE_DIR}/testdata/blender/shapes_stereo.exr
         --views left,right,left -o stereo_twice.exr)
cli_test(stereo_png_one_view 0
         "warning: .*holds one view: rendering 'left' of left, right.*wrote stereo_one\\.png"
         ${PROJECT_SOURCE_DIR}/testdata/blender/shapes_stereo.exr
         -o stereo_one.png)
# Warnings: once each on stderr, silenced by --quiet.
cli_test(external_crypto_16bit_warning 0
         "comicpass: warning: .*capi_karma_cpu_solaris_one_crypto_16bit\\.exr: Cryptomatte 'CryptoObject' is stored as 16-bit half"
         ${EXT}/capi_karma_cpu_solaris_one_crypto_16bit.exr --passes flat
         --set flat.base=beauty -o ext_crypto16.png)
cli_test(external_quiet_silences_warnings 0 "^ ?$"
         ${EXT}/capi_karma_cpu_solaris_one_crypto_16bit.exr --passes flat
         --set flat.base=beauty -q -o ext_crypto16_quiet.png)
# Per-object looks by Cryptomatte name (line sets).
set(CRYPTO_SHAPES ${PROJECT_SOURCE_DIR}/testdata/blender/shapes_crypto.exr)
cli_test(object_looks_set_for 0 "wrote object_looks\\.png"
         ${CRYPTO_SHAPES} --set-for object:ring outline.ink_color=1,0,0
         --set-for "object:pole.*" passes=flat,outline -o object_looks.png)
cli_test(object_looks_file 0 "wrote object_looks_file\\.png"
         --look ${PROJECT_SOURCE_DIR}/testdata/looks/line_sets.toml
         ${CRYPTO_SHAPES} -o object_looks_file.png)
cli_test(object_looks_unmatched 0
         "warning: .*shapes_crypto\\.exr: the look for object:rign \\(--set-for object:rign outline\\.ink_color=1,0,0\\) matches no object of Cryptomatte 'ViewLayer\\.CryptoObject' \\(did you mean 'ring'\\?\\); its names are: 'floor', 'ball'"
         ${CRYPTO_SHAPES} --set-for object:rign outline.ink_color=1,0,0
         -o object_looks_unmatched.png)
cli_test(object_looks_no_cryptomatte 0
         "warning: .*shapes\\.exr: the look for object:ring .* is not used: the file has no object Cryptomatte \\(enable the Cryptomatte object pass"
         ${PROJECT_SOURCE_DIR}/testdata/blender/shapes.exr
         --set-for object:ring outline.ink_color=1,0,0 -o object_looks_none.png)
cli_test(object_looks_bad_selector 2
         "--set-for ring outline\\.ink_color=1,0,0: 'ring' is not an object selector; expected object:NAME, material:NAME or asset:NAME"
         NO_OUTPUT object_looks_bad.png ${CRYPTO_SHAPES}
         --set-for ring outline.ink_color=1,0,0 -o object_looks_bad.png)
cli_test(object_looks_bad_key 2
         "--set-for object:ring outline\\.ink_colr=1: 'outline\\.ink_colr' is not a parameter \\(did you mean 'outline\\.ink_color'\\?\\)"
         NO_OUTPUT object_looks_key.png ${CRYPTO_SHAPES}
         --set-for object:ring outline.ink_colr=1 -o object_looks_key.png)
cli_test(object_looks_manifest_listed 0
         "ViewLayer\\.CryptoObject +3 ranks, 32-bit, 8 names in the embedded manifest.*names: 'floor', 'ball', 'box', 'ring', 'pole\\.1'"
         --list-aovs ${CRYPTO_SHAPES})
cli_test(object_looks_sidecar_listed 0
         "crypto_asset +3 ranks, 32-bit, 8 names in sidecar_manifest\\.crypto_asset\\.json"
         --list-aovs ${EXT}/crypto_sidecar_manifest.exr)

# A frame rendered alone, as a farm task renders it, is the same frame of a
# sequence run, bit for bit (boil and the noise seed depend on the frame
# number only; nothing is carried from frame to frame), with two frames in
# flight at once.
add_test(NAME cli.sequence_frame_equals_single_frame
         COMMAND bash -c "set -e; mkdir -p alone; $<TARGET_FILE:comicpass> -q '${PROJECT_SOURCE_DIR}/testdata/blender/motion/orbit_####.exr' --frames 1-6 --jobs 2 --set outline.distortion=1.5 --set outline.boil=2 --data-type float --masks -o alone/seq_####.exr; $<TARGET_FILE:comicpass> -q '${PROJECT_SOURCE_DIR}/testdata/blender/motion/orbit_0003.exr' --set outline.distortion=1.5 --set outline.boil=2 --data-type float --masks -o alone/single_0003.exr; idiff -fail 0 -failpercent 0 alone/seq_0003.exr alone/single_0003.exr; ! idiff -fail 0 -failpercent 0 alone/seq_0002.exr alone/single_0003.exr > /dev/null")
set_tests_properties(cli.sequence_frame_equals_single_frame PROPERTIES
                     FIXTURES_REQUIRED cli_files WORKING_DIRECTORY ${FIXTURES})
