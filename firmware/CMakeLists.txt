# The vehicle firmware for the ATmega328P, built with Debian's avr-g++ (C++14
# dialect, no libstdc++, no Arduino core). It is a custom target rather than a
# second toolchain so that one configure builds host and firmware together.
find_program(AVR_GXX avr-g++)
find_program(AVR_OBJCOPY avr-objcopy)
find_program(AVR_SIZE avr-size)
if(NOT AVR_GXX OR NOT AVR_OBJCOPY OR NOT AVR_SIZE)
  message(STATUS "avr-g++ not found: the firmware is not built (scripts/deps.sh installs gcc-avr)")
  return()
endif()

set(FW_DIR ${CMAKE_BINARY_DIR}/firmware)
set(FW_ELF ${FW_DIR}/mecanum-fw.elf)
set(FW_HEX ${FW_DIR}/mecanum-fw.hex)
file(GLOB FW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/avr/*.cpp)
file(GLOB FW_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.h ${CMAKE_CURRENT_SOURCE_DIR}/avr/*.h)
set(FW_FLAGS
  -mmcu=atmega328p -DF_CPU=16000000UL -Os -std=gnu++14
  -fno-exceptions -fno-rtti -fno-threadsafe-statics
  -fno-tree-switch-conversion  # switch tables would land in RAM
  # Flash is the scarce resource: shared register save/restore sequences
  # (-mcall-prologues, ~950 bytes; ISRs are not affected) and call -> rcall
  # relaxation by the linker (-mrelax, ~270 bytes).
  -mcall-prologues -mrelax
  # Whole-program optimisation (-flto) with inlining only where it saves
  # (small and called-once functions stay calls: inlined, they are copied
  # into each caller) and without GCSE/loop-invariant hoisting (they spill
  # registers on the AVR): ~600 bytes together. -mstrict-X: pointer accesses
  # through X only where the chip can (no emulated displacement, ~120 bytes).
  # No loop counter rewriting and no dominator-based jump threading (they
  # duplicate code here: ~65 bytes).
  -flto -fno-inline-small-functions -fno-inline-functions-called-once
  -fno-gcse -fno-move-loop-invariants -mstrict-X
  -fno-tree-loop-ivcanon -fno-tree-dominator-opts
  -ffunction-sections -fdata-sections -Wall -Wextra -Werror
  -I${CMAKE_CURRENT_SOURCE_DIR}/core -I${CMAKE_CURRENT_SOURCE_DIR}/avr)
add_custom_command(
  OUTPUT ${FW_ELF} ${FW_HEX}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FW_DIR}
  COMMAND ${AVR_GXX} ${FW_FLAGS} ${FW_SOURCES} -Wl,--gc-sections -o ${FW_ELF}
  COMMAND ${AVR_OBJCOPY} -O ihex -R .eeprom ${FW_ELF} ${FW_HEX}
  COMMAND ${AVR_SIZE} -C --mcu=atmega328p ${FW_ELF}
  DEPENDS ${FW_SOURCES} ${FW_HEADERS}
  COMMENT "Building firmware mecanum-fw.elf (ATmega328P)"
  VERBATIM)
add_custom_target(firmware ALL DEPENDS ${FW_ELF} ${FW_HEX})
set(MECANUM_FIRMWARE_ELF ${FW_ELF} PARENT_SCOPE)
