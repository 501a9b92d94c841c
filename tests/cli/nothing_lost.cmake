# Nothing lost, nothing read that should not be: a full disk, hostile
# inputs made by the tests themselves, interrupted runs.

# A full disk is reported for every format, and the frame that was there
# is kept (needs root for its tmpfs; skipped otherwise).
add_test(NAME cli.disk_full
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/disk_full.sh
                 $<TARGET_FILE:comicpass> ${WIDE}
                 ${PROJECT_SOURCE_DIR}/testdata/blender/shapes_stereo.exr
                 ${CMAKE_CURRENT_BINARY_DIR}/disk_full)
set_tests_properties(cli.disk_full PROPERTIES SKIP_RETURN_CODE 77)

foreach(case deep_dotted_key deep_headers sidecar_out_of_folder sidecar_fifo
             sidecar_device display_window display_window_stdin stdin_not_exr
             stdin_past_its_header fifo_input device_input fifo_look
             fifo_ocio_config folder_ocio_env fifo_strokes empty_strokes
             truncated_strokes output_is_folder output_symlink_and_mode
             tiff_reproducible sighup_mid_write stale_after_sigkill out_of_memory)
  add_test(NAME cli.nothing_lost_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/nothing_lost.sh ${case}
                   $<TARGET_FILE:comicpass> ${SHAPES}
                   ${PROJECT_SOURCE_DIR}/testdata/external/crypto_sidecar_manifest.exr
                   ${CMAKE_CURRENT_BINARY_DIR}/nothing_lost)
  set_tests_properties(cli.nothing_lost_${case} PROPERTIES TIMEOUT 120
                       ENVIRONMENT "OCIO=;CLI_ONE_COLOUR=1"
                       SKIP_RETURN_CODE 77)
endforeach()
