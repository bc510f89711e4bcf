#pragma once
// Constant strings and tables in program memory. On the AVR, data is copied to
// scarce RAM at start-up unless it is PROGMEM and read back with LPM
// (pgm_read_byte); on the host there is one address space and these are plain
// constants. A distinct pointer type (FStr) keeps flash and RAM strings apart:
// passing one where the other is expected does not compile.

#include <stdint.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
#define MFW_FLASH PROGMEM
/// A string literal in flash, as FStr (only inside functions: PSTR makes a local static).
#define MFW_F(s) (reinterpret_cast<::mecanum_fw::FStr>(PSTR(s)))
#else
#define MFW_FLASH
#define MFW_F(s) (reinterpret_cast<::mecanum_fw::FStr>(s))
#endif

namespace mecanum_fw {

struct FlashChar;  ///< opaque: a character in program memory
typedef const FlashChar* FStr;

inline char flash_char(FStr p) {
#ifdef __AVR__
  return static_cast<char>(pgm_read_byte(reinterpret_cast<const char*>(p)));
#else
  return *reinterpret_cast<const char*>(p);
#endif
}

inline uint32_t flash_u32(const uint32_t* p) {
#ifdef __AVR__
  return pgm_read_dword(p);  // inline LPMs: no call, unlike memcpy_P
#else
  return *p;
#endif
}

/// Copies n bytes of a flash table entry into RAM.
inline void flash_copy(void* dst, const void* src, uint8_t n) {
#ifdef __AVR__
  memcpy_P(dst, src, n);
#else
  for (uint8_t i = 0; i < n; ++i)
    static_cast<uint8_t*>(dst)[i] = static_cast<const uint8_t*>(src)[i];
#endif
}

}  // namespace mecanum_fw
