// What an options struct's header needs of the options toolkit (twist/io/options.h): the names
// of its table and of a YAML node, without yaml-cpp's headers.
#pragma once

namespace YAML {
class Node;
}

namespace twist::io {
template <class S>
class Fields;
}  // namespace twist::io
