# The command line's mistakes, each with a message of comicpass's own that
# names the option and gives the fix (never the argument parser's).
cli_test(msg_unknown_option 2
         "^comicpass: --outptu: not an option \\(did you mean --output\\?\\); see comicpass --help $"
         --outptu x.png)
cli_test(msg_set_key_space_value 2
         "^comicpass: --set outline\\.radius 3: --set takes KEY=VALUE: --set outline\\.radius=3 $"
         NO_OUTPUT msg1.png ${SHAPES} --set outline.radius 3 -o msg1.png)
cli_test(msg_aov_without_layer 2
         "--aov albedo: --aov takes KEY=VALUE: --aov albedo=ViewLayer\\.DiffCol"
         NO_OUTPUT msg2.png ${SHAPES} --aov albedo -o msg2.png)
cli_test(msg_threads_not_a_number 2
         "^comicpass: --threads abc: expected a whole number from 0 to 1024 $"
         ${SHAPES} --threads abc)
cli_test(msg_output_twice 2
         "^comicpass: -o/--output is given twice \\(a\\.png, then b\\.png\\); expected it once $"
         NO_OUTPUT a.png ${SHAPES} -o a.png -o b.png)
cli_test(msg_two_inputs 2
         "^comicpass: a\\.exr and b\\.exr: two inputs; comicpass renders one file, or one sequence given as a pattern"
         a.exr b.exr)
cli_test(msg_short_option_equals 2
         "^comicpass: -o=x\\.png: a short option takes its value after a space: -o x\\.png $"
         NO_OUTPUT =x.png ${SHAPES} -o=x.png)
cli_test(msg_quiet_and_verbose 2
         "^comicpass: -q/--quiet and -v/--verbose contradict each other; give one $"
         ${SHAPES} --quiet --verbose)
cli_test(msg_two_listings 2
         "^comicpass: --list-aovs and --list-params: one listing at a time $"
         --list-aovs --list-params ${SHAPES})
cli_test(msg_value_missing 2 "^comicpass: -o: expected FILE after it $" ${SHAPES} -o)
cli_test(msg_parameter_without_pass 2
         "'radius' is not a parameter \\(did you mean 'dots\\.radius' or 'outline\\.radius'\\?\\)"
         ${SHAPES} --set radius=3)
cli_test(msg_choice_did_you_mean 2
         "bad value 'pixel' for size\\.mode \\(choice\\): not one of the choices \\(did you mean 'pixels'\\?\\)"
         ${SHAPES} --set size.mode=pixel)
cli_test(msg_number_out_of_range 2
         "bad value '1e400' for outline\\.radius \\(float\\): out of range; expected 0 \\.\\. 32 px"
         ${SHAPES} --set outline.radius=1e400)
cli_test(msg_set_passes 0 "wrote msg3\\.png" ${SHAPES} --set passes=flat,outline -o msg3.png)
cli_test(msg_attached_values_still_work 0 "wrote msg4\\.png"
         ${SHAPES} -omsg4.png --threads=2)

# Logs a farm can read: a chunk wholly past the shot's end has nothing to
# do and succeeds; missing frames are listed as ranges.
set(ORBIT "${PROJECT_SOURCE_DIR}/testdata/blender/motion/orbit_####.exr")
cli_test(chunk_past_the_end 0
         "frames 11-20 are all past the ends of the sequence \\(--frames-clamp\\): nothing to do"
         "${ORBIT}" --frames 11-20 --frames-clamp -o "past_####.png")
cli_test(missing_frames_as_ranges 1
         "orbit_####\\.exr: 14 of 20 requested frames are missing: 0, 7-19 \\(nothing was rendered"
         "${ORBIT}" --frames 0-19 -o "missing_####.png")
cli_test(no_frames_at_all 1 "no frames of this sequence exist"
         "${PROJECT_SOURCE_DIR}/testdata/blender/motion/nothing_####.exr" --frames 1-5 --frames-clamp -o "none_####.png")

# A warning every frame of a sequence gives is printed once, with the count
# of frames it applies to at the end.
add_test(NAME cli.warning_once_per_run
         COMMAND bash -c "set -e; rm -rf once && mkdir once; for i in 1 2 3; do cp '${PROJECT_SOURCE_DIR}/testdata/blender/shapes_index0.exr' once/in_000$i.exr; done; out=$($<TARGET_FILE:comicpass> 'once/in_####.exr' --frames 1-3 --jobs 1 -o 'once/out_####.png' 2>&1); echo \"$out\"; [ $(grep -c 'IndexOB.X is 0 on every row' <<<\"$out\") = 2 ]; grep -q 'the warning \"ViewLayer.IndexOB.X is 0 on every row probed (8 across the f...\" applies to 3 of the 3 frames' <<<\"$out\"")
set_tests_properties(cli.warning_once_per_run PROPERTIES
                     FIXTURES_REQUIRED cli_files WORKING_DIRECTORY ${FIXTURES})

# Settings that would be ignored are refused.
cli_test(msg_strokes_without_style 2
         "^comicpass: --set shade\\.strokes=map\\.png: shade\\.strokes is used only with shade\\.style=strokes; expected shade\\.style=strokes set as well $"
         NO_OUTPUT msg5.png ${SHAPES} --set shade.strokes=map.png -o msg5.png)
cli_test(msg_frame_with_a_pattern 2
         "^comicpass: --frame 2: sets the frame number of a single input; with the sequence .*orbit_####\\.exr, choose frames with --frames 2 $"
         "${ORBIT}" --frame 2 -o "msg6_####.png")

# --list-params --json (docs/JSON.md): valid JSON, every parameter, the
# value a --set gives and where it came from.
add_test(NAME cli.list_params_json
         COMMAND bash -c "$<TARGET_FILE:comicpass> --list-params --json --set outline.radius=3 | python3 -c \"import json, sys; d = json.load(sys.stdin); assert d['schema'] == 'comicpass.params/1'; p = {x['key']: x for x in d['params']}; assert len(p) == len(d['params']) > 50; r = p['outline.radius']; assert (r['type'], r['default'], r['value'], r['set_by'], r['unit'], r['min'], r['max']) == ('float', 2.0, 3.0, '--set outline.radius=3', 'px', 0.0, 32.0), r; m = p['size.mode']; assert m['choices'] == ['reference', 'pixels'] and m['default'] == 'reference', m; print(len(p), 'parameters')\"")
cli_test(msg_json_without_a_listing 2
         "^comicpass: --json: prints a listing as JSON, and nothing else; expected --list-params, --list-aovs, --list-renderers or --list-colorspaces with it $"
         --json ${SHAPES} -o json.png)
# The other listings as JSON: their schemas and what they must carry.
add_test(NAME cli.list_aovs_json
         COMMAND bash -c "$<TARGET_FILE:comicpass> --list-aovs --json ${PROJECT_SOURCE_DIR}/testdata/blender/shapes_crypto.exr | python3 -c \"import json, sys; d = json.load(sys.stdin); assert d['schema'] == 'comicpass.aovs/1'; assert d['renderer']['name'] == 'blender' and d['renderer']['auto_detected'], d['renderer']; r = {x['role']: x for x in d['roles']}; assert r['normal']['channels'] == ['ViewLayer.Normal.X', 'ViewLayer.Normal.Y', 'ViewLayer.Normal.Z'] and r['normal']['space'] == 'world', r['normal']; assert any(c['name'] == 'ViewLayer.CryptoObject' and c['ranks'] == 3 and c['names'] == 8 for c in d['cryptomattes']), d['cryptomattes']; s = d['scale']; assert s['frame_height'] == 180 and abs(s['pixel_scale'] - 1 / 6) < 1e-6, s; h = {x['key']: x for x in s['sizes']}; assert h['outline.radius']['held'] and h['outline.radius']['drawn'] == 1.0, h; assert any(l['layer'] == 'ViewLayer.Normal' for l in d['layers']); print(len(d['layers']), 'layers')\"")
add_test(NAME cli.list_renderers_json
         COMMAND bash -c "$<TARGET_FILE:comicpass> --list-renderers --json | python3 -c \"import json, sys; d = json.load(sys.stdin); assert d['schema'] == 'comicpass.renderers/1'; n = {x['name']: x for x in d['renderers']}; assert {'blender', 'arnold', 'karma'} <= set(n), list(n); roles = {r['role'] for r in n['blender']['roles']}; assert {'normal', 'albedo', 'depth'} <= roles, roles; print(len(n), 'renderers')\"")
add_test(NAME cli.list_colorspaces_json
         COMMAND bash -c "$<TARGET_FILE:comicpass> --list-colorspaces --json | python3 -c \"import json, sys; d = json.load(sys.stdin); assert d['schema'] == 'comicpass.colorspaces/1'; names = [c['name'] for c in d['colorspaces']]; assert d['working_space'] in names, d['working_space']; assert 'scene_linear' in d['roles'], d['roles']; assert d['display'] in [x['name'] for x in d['displays']]; print(len(names), 'colour spaces')\"")

# Shell completion from the tables: bash (with bash-completion, as a
# login shell has it) offers options, parameter keys and choice values;
# the zsh script parses.
add_test(NAME cli.completion_bash
         COMMAND bash -c "set -e; s=$<TARGET_FILE_DIR:comicpass>/completion/comicpass.bash; c='${CMAKE_CURRENT_SOURCE_DIR}/cli/complete.sh'; [ \"$(bash $c $s 'comicpass --outp' comicpass --outp)\" = \"$(printf -- '--output\\n--output-space')\" ]; [ \"$(bash $c $s 'comicpass --set outline.ker' comicpass --set outline.ker)\" = outline.kernel= ]; [ \"$(bash $c $s 'comicpass --set outline.kernel=c' comicpass --set outline.kernel = c)\" = circle ]; [ \"$(bash $c $s 'comicpass --set page.background=tr' comicpass --set page.background = tr)\" = transparent ]; [ \"$(bash $c $s 'comicpass --renderer arn' comicpass --renderer arn)\" = arnold ]; echo completes")
add_test(NAME cli.completion_zsh
         COMMAND zsh -n $<TARGET_FILE_DIR:comicpass>/completion/comicpass.zsh)

# A former key still works, with a warning naming the new one.
cli_test(msg_former_key_warns 0
         "^comicpass: warning: --set shade\\.light=phong: shade\\.light is now light\\.source \\(the former key is still accepted\\) comicpass: wrote msg7\\.png $"
         ${SHAPES} --set shade.light=phong -o msg7.png)

# Names of renderers and OCIO displays get a "did you mean" too.
cli_test(msg_renderer_did_you_mean 2
         "^comicpass: --renderer: unknown renderer 'blendr' \\(did you mean 'blender'\\?\\); expected one of: blender,"
         ${SHAPES} --renderer blendr -o msg8.png)
cli_test(msg_display_did_you_mean 2
         "no such display in the OCIO config \\(did you mean 'sRGB - Display'\\?\\)"
         ${SHAPES} --display "sRGB - Displya" -o msg9.png)

# Paper: a JPEG never has a black sky, and says so when transparency was
# asked for; a texture that cannot be read names the parameter and file.
cli_test(msg_paper_jpeg_has_no_alpha 0
         "warning: .*shapes\\.exr: the output format has no alpha: the background is paper \\(page\\.color\\) instead of transparent; write EXR, PNG or TIFF to keep it"
         ${SHAPES} --set page.background=transparent -o paper1.jpg)
cli_test(msg_paper_texture_missing 1
         "^comicpass: nope\\.png: no such file; expected a PNG image \\(grey or colour, 8 or 16 bits, at most 8192 pixels a side\\) to tile under the frame \\(page\\.texture\\) $"
         NO_OUTPUT paper2.png ${SHAPES} --set page.texture=nope.png -o paper2.png)
cli_test(msg_paper_background_choice 2
         "page\\.background.*'papr'.*did you mean 'paper'"
         NO_OUTPUT paper3.png ${SHAPES} --set page.background=papr -o paper3.png)
cli_test(msg_colorspace_did_you_mean 2
         "^comicpass: --working-space ACEScq: no such colour space or role in the OCIO config \\(did you mean 'ACEScg'\\?\\); expected one of: "
         NO_OUTPUT cs.png ${SHAPES} --working-space ACEScq -o cs.png)
# One concept, one name across passes: the outline's ink is ink_color and
# ink_mode as the shade pass's is, its crease angles min_ and max_ as its
# gaps are; the former keys still work, with a warning naming the new one.
cli_test(msg_outline_color_is_ink_color 0
         "^comicpass: warning: --set outline\\.color=1,0,0: outline\\.color is now outline\\.ink_color \\(the former key is still accepted\\) comicpass: warning: --set outline\\.crease_min=30: outline\\.crease_min is now outline\\.min_crease \\(the former key is still accepted\\) comicpass: wrote msg_ink\\.png $"
         ${SHAPES} --set outline.color=1,0,0 --set outline.crease_min=30 -o msg_ink.png)
