# Embed a text file in a C++ source as `const char* <SYMBOL>`.
#   cmake -DINPUT=... -DOUTPUT=... -DSYMBOL=... -P embed_text.cmake
file(READ "${INPUT}" content)
file(WRITE "${OUTPUT}"
  "// Generated from ${INPUT_NAME} by cmake/embed_text.cmake; do not edit.\n"
  "namespace comicpass {\nextern const char* const ${SYMBOL};\n"
  "const char* const ${SYMBOL} = R\"__EMBED__(${content})__EMBED__\";\n}\n")
