# Asserts the firmware's memory budgets from the ELF's section sizes (run by
# ctest as firmware_budget): flash = .text + .data (the initial values of
# .data live in flash too) <= 16384 bytes, static RAM = .data + .bss +
# .noinit <= 1024 bytes (the other 1 KB of the ATmega328P is the stack's).
# Usage: cmake -DAVR_SIZE=avr-size -DELF=mecanum-fw.elf -P check_budget.cmake
execute_process(COMMAND ${AVR_SIZE} -A ${ELF} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "avr-size failed on ${ELF}")
endif()
foreach(section text data bss noinit)
  set(${section} 0)
  if(out MATCHES "\n\\.${section}[ \t]+([0-9]+)")
    set(${section} ${CMAKE_MATCH_1})
  endif()
endforeach()
math(EXPR flash "${text} + ${data}")
math(EXPR ram "${data} + ${bss} + ${noinit}")
message(STATUS "firmware flash ${flash} of 16384 bytes, static RAM ${ram} of 1024 bytes")
if(flash GREATER 16384)
  message(FATAL_ERROR "flash budget exceeded: ${flash} > 16384 bytes")
endif()
if(ram GREATER 1024)
  message(FATAL_ERROR "RAM budget exceeded: ${ram} > 1024 bytes")
endif()
