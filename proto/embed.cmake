# Turns a binary file into a C++ source defining muons_descriptor_set / _size.
file(READ ${IN} hex HEX)
string(LENGTH "${hex}" n)
math(EXPR bytes "${n} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," body "${hex}")
file(WRITE ${OUT} "// Generated from ${IN}\n#include <cstddef>\nextern const unsigned char muons_descriptor_set[] = {${body}};\nextern const std::size_t muons_descriptor_set_size = ${bytes};\n")
