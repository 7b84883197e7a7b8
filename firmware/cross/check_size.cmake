# Fails when a firmware image outgrows its budget: flash = text + data, RAM = data + bss [bytes].
# The budget is that of the smallest MCU the box is meant for (STM32F103C8: 64 KB flash, 20 KB RAM),
# with room left for the board layer and the USB stack.
execute_process(COMMAND ${SIZE} -B ${ELF} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${SIZE} ${ELF} failed")
endif()
string(REGEX MATCH "\n *([0-9]+)[ \t]+([0-9]+)[ \t]+([0-9]+)" _ "${out}")
math(EXPR flash "${CMAKE_MATCH_1} + ${CMAKE_MATCH_2}")
math(EXPR ram "${CMAKE_MATCH_2} + ${CMAKE_MATCH_3}")
message(STATUS "${ELF}: flash ${flash} B (budget ${FLASH_BUDGET}), RAM ${ram} B (budget ${RAM_BUDGET})")
if(flash GREATER FLASH_BUDGET OR ram GREATER RAM_BUDGET)
  message(FATAL_ERROR "over budget: flash ${flash} > ${FLASH_BUDGET} or RAM ${ram} > ${RAM_BUDGET}")
endif()
