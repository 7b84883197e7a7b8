# Writes OUTPUT, a C++ source defining mvalign::proto_schema::kBfbs with the bytes of INPUT.
file(READ ${INPUT} hex HEX)
string(LENGTH "${hex}" hex_length)
math(EXPR size "${hex_length} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
file(WRITE ${OUTPUT} "// Generated from mvalign.bfbs by proto/embed_bytes.cmake; do not edit.\n#include <cstddef>\n\nnamespace mvalign::proto_schema {\nextern const unsigned char kBfbs[] = {\n${bytes}};\nextern const std::size_t kBfbsSize = ${size};\n}  // namespace mvalign::proto_schema\n")
