// libFuzzer harness: every byte string through the verified decoder and every read a receiver
// makes of the message (handle.hpp). Built by scripts/fuzz.sh with clang
// (-fsanitize=fuzzer,address,undefined); corpus of found inputs: tests/fuzz/corpus/decode/.
#include "handle.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fsi::fuzz::Aligned a(data, size);
  // the first byte (when present) picks the mesh size the receiver expects
  const std::size_t expected = size ? (data[0] & 7) : 0;
  (void)fsi::fuzz::walk_message(a.bytes(), expected);
  return 0;
}
