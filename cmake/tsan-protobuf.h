// Force-included in TSan builds (CMakeLists.txt, PITWALL_SANITIZE=thread).
// google/protobuf/map_field.h gives MapFieldBase two more members when
// __SANITIZE_THREAD__ is defined; Debian's libprotobuf.so is compiled
// without TSan, so the library and TSan-built code disagree on where a map
// field's members lie, and reading a map through reflection crashes
// (docs/testing.md, Sanitizers). libstdc++ reads the macro first
// (c++config.h: _GLIBCXX_TSAN stays on); protobuf's headers then see the
// layout the library was built with. Project code asks PITWALL_TSAN instead.
#include <bits/c++config.h>
#undef __SANITIZE_THREAD__
#define PITWALL_TSAN 1
