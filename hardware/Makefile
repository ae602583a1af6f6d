# Host build of the Control Lab firmware core (the Due sketch is built by the Arduino IDE).
#   make -C hardware test      build + run the host tests (frames, device, sims vectors),
#                              then m3-test and sketch-check
#   make -C hardware lib       build/libcontrol_core.so for ctypes (virtual device)
#   make -C hardware vectors   regenerate vectors/ from sims (needs the project venv)
#   make -C hardware cards     regenerate firmware/core/controller_cards.hpp and the
#                              PROTOCOL.md §5 table from the sims controller cards
#   make -C hardware sketch-sources   copy core/ into the sketch folder for the Arduino IDE
#   make -C hardware m3-test   the core + test programs for Cortex-M3 (soft-float double like
#                              the Due) under QEMU mps2-an385, vectors via semihosting
#   make -C hardware m3-timing instructions per Device::tick() etc. under QEMU -icount
#                              (m3/bench_tick.cpp), writes ../bench/results/m3-tick-<date>.json
#   make -C hardware m3-dadd-check    libgcc's __aeabi_dadd against exactly rounded sums
#   make -C hardware m3-dadd-audit    per vector: additions in libgcc's d = 33 corner
#   make -C hardware sketch-check     build + run shim/test_sketch.cpp
CXX ?= g++
# -ffp-contract=off: no fused multiply-add, so the arithmetic rounds exactly like sims
CXXFLAGS ?= -std=c++17 -Wall -Wextra -Werror -O2 -ffp-contract=off
PYTHON ?= $(if $(wildcard ../.venv/bin/python),../.venv/bin/python,python3)

CORE_DIR := firmware/core
BUILD := build
CORE_SRC := $(CORE_DIR)/framing.cpp $(CORE_DIR)/controllers.cpp $(CORE_DIR)/device.cpp
CORE_HDR := $(wildcard $(CORE_DIR)/*.hpp) $(CORE_DIR)/c_api.h
TEST_SRC := tests/test_main.cpp tests/test_framing.cpp tests/test_device.cpp \
            tests/test_vectors.cpp tests/test_sensors.cpp
VECTORS := $(wildcard vectors/*.csv)

.PHONY: all test host-test lib vectors cards sketch-sources clean m3-test m3-build \
        m3-timing m3-dadd-check m3-dadd-audit sketch-check

all: test lib

$(BUILD)/test_core: $(CORE_SRC) $(TEST_SRC) $(CORE_HDR) tests/test_util.hpp | $(BUILD)
	$(CXX) $(CXXFLAGS) -I$(CORE_DIR) -o $@ $(CORE_SRC) $(TEST_SRC)

$(BUILD)/libcontrol_core.so: $(CORE_SRC) $(CORE_DIR)/c_api.cpp $(CORE_HDR) | $(BUILD)
	$(CXX) $(CXXFLAGS) -fPIC -shared -I$(CORE_DIR) -o $@ $(CORE_SRC) $(CORE_DIR)/c_api.cpp

$(BUILD):
	mkdir -p $@

# host tests, then the Cortex-M3 build under QEMU, then the sketch through the shim
test: host-test
	@$(MAKE) --no-print-directory m3-test
	@$(MAKE) --no-print-directory sketch-check

host-test: $(BUILD)/test_core lib
	./$(BUILD)/test_core $(VECTORS)

lib: $(BUILD)/libcontrol_core.so

vectors:
	$(PYTHON) vectors/make_vectors.py

cards:
	$(PYTHON) controller_cards.py

sketch-sources:
	mkdir -p firmware/control_lab/src/core
	cp $(CORE_DIR)/*.hpp $(CORE_DIR)/framing.cpp $(CORE_DIR)/controllers.cpp \
	   $(CORE_DIR)/device.cpp firmware/control_lab/src/core/

clean:
	rm -rf $(BUILD)

# ---------------------------------------------------------------- Cortex-M3 under QEMU
# The Due's arithmetic: Cortex-M3 Thumb-2, IEEE double in software (libgcc's __aeabi_d*),
# no FMA. newlib + librdimon: stdio and fopen of the vector CSVs on the host through
# semihosting; m3/startup.c builds argv from SYS_GET_CMDLINE (QEMU: the kernel name and
# -append) and exits with main's status through SYS_EXIT_EXTENDED.
ARM_CC ?= arm-none-eabi-gcc
ARM_CXX ?= arm-none-eabi-g++
QEMU ?= qemu-system-arm
M3_TIMEOUT ?= 120
M3_ARCH := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
M3_OPT := -O2 -ffp-contract=off
# -Wno-psabi: only notes that GCC 7.1 changed how std::vector iterators are passed
M3_CXXFLAGS := -std=c++17 -Wall -Wextra -Werror $(M3_OPT) $(M3_ARCH) -ffunction-sections \
               -fdata-sections -Wno-psabi
M3_CFLAGS := -std=c11 -Wall -Wextra -Werror $(M3_OPT) $(M3_ARCH)
M3_LDFLAGS := $(M3_ARCH) --specs=rdimon.specs -nostartfiles -T m3/link.ld -Wl,--gc-sections \
              -Wl,--wrap=printf,--wrap=fprintf,--wrap=snprintf,--wrap=vprintf \
              -Wl,--wrap=vfprintf,--wrap=vsnprintf
M3_BUILD := $(BUILD)/m3
QEMU_M3 := $(QEMU) -M mps2-an385 -nographic -monitor none \
           -semihosting-config enable=on,target=native
# yes when the cross compiler, newlib's librdimon and QEMU are all there
HAVE_M3 := $(shell command -v $(ARM_CXX) >/dev/null 2>&1 && \
             command -v $(QEMU) >/dev/null 2>&1 && \
             test -f "$$($(ARM_CC) $(M3_ARCH) -print-file-name=librdimon.a)" && echo yes)
M3_INSTALL := install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
M3_DEPS := $(CORE_SRC) $(CORE_HDR) m3/link.ld
M3_RT := $(M3_BUILD)/startup.o $(M3_BUILD)/printf_c99.o

$(M3_BUILD):
	mkdir -p $@

$(M3_BUILD)/%.o: m3/%.c m3/semihost.h | $(M3_BUILD)
	$(ARM_CC) $(M3_CFLAGS) -c -o $@ $<

# every test program of test_core, the same sources as the host build
$(M3_BUILD)/test_core.elf: $(M3_DEPS) $(TEST_SRC) tests/test_util.hpp $(M3_RT)
	$(ARM_CXX) $(M3_CXXFLAGS) -I$(CORE_DIR) -o $@ $(CORE_SRC) $(TEST_SRC) $(M3_RT) \
	    $(M3_LDFLAGS) -Wl,-Map=$@.map

$(M3_BUILD)/bench_tick.elf: $(M3_DEPS) m3/bench_tick.cpp $(M3_RT)
	$(ARM_CXX) $(M3_CXXFLAGS) -I$(CORE_DIR) -o $@ $(CORE_SRC) m3/bench_tick.cpp $(M3_RT) \
	    $(M3_LDFLAGS)

$(M3_BUILD)/dadd_check.elf: m3/dadd_check.cpp $(M3_RT) m3/link.ld
	$(ARM_CXX) $(M3_CXXFLAGS) -o $@ m3/dadd_check.cpp $(M3_RT) $(M3_LDFLAGS)

# every double addition of the test programs through m3/dadd_audit.c (the libgcc corner)
M3_WRAP_DADD := -Wl,--wrap=__aeabi_dadd,--wrap=__aeabi_dsub
$(M3_BUILD)/dadd_audit.o: m3/dadd_audit.c | $(M3_BUILD)
	$(ARM_CC) $(M3_CFLAGS) -c -o $@ $<
$(M3_BUILD)/dadd_fix.o: m3/dadd_audit.c | $(M3_BUILD)
	$(ARM_CC) $(M3_CFLAGS) -DM3_DADD_FIX=1 -c -o $@ $<
$(M3_BUILD)/test_core_audit.elf: $(M3_DEPS) $(TEST_SRC) tests/test_util.hpp $(M3_RT) \
                                 $(M3_BUILD)/dadd_audit.o
	$(ARM_CXX) $(M3_CXXFLAGS) -I$(CORE_DIR) -o $@ $(CORE_SRC) $(TEST_SRC) $(M3_RT) \
	    $(M3_BUILD)/dadd_audit.o $(M3_LDFLAGS) $(M3_WRAP_DADD)
$(M3_BUILD)/dadd_check_fixed.elf: m3/dadd_check.cpp $(M3_RT) $(M3_BUILD)/dadd_fix.o m3/link.ld
	$(ARM_CXX) $(M3_CXXFLAGS) -o $@ m3/dadd_check.cpp $(M3_RT) $(M3_BUILD)/dadd_fix.o \
	    $(M3_LDFLAGS) $(M3_WRAP_DADD)

ifeq ($(HAVE_M3),yes)
# each vector alone through the audited build: which vectors meet the corner, how often
# libgcc rounds it 1 ulp off, and whether the vector still replays bit for bit
m3-dadd-audit: $(M3_BUILD)/test_core_audit.elf
	@for f in $(VECTORS); do \
	    out=$$(timeout $(M3_TIMEOUT) $(QEMU_M3) -kernel $< -append "$$f"); \
	    printf '%-40s %s  %s\n' "$$f" "$$(echo "$$out" | grep -o 'bit-equal [a-zA-Z]*' | \
	        sort | uniq -c | tr -s ' ' | tr '\n' ' ')" "$$(echo "$$out" | \
	        grep 'dadd-audit: [0-9]' | sed 's/dadd-audit: //')"; \
	    echo "$$out" | grep 'dadd-audit: libgcc' | head -n 3 | sed 's/^/    /'; \
	done

m3-build: $(M3_BUILD)/test_core.elf $(M3_BUILD)/test_core_audit.elf $(M3_BUILD)/bench_tick.elf \
          $(M3_BUILD)/dadd_check.elf

# libgcc's soft-float addition against an exactly rounded reference (controllers.cpp's
# claim about the crane's cos step): m3/dadd_cases.py writes the operands and sums
m3-dadd-check: $(M3_BUILD)/dadd_check.elf m3/dadd_cases.py vectors/crane_linearizing_fig15.16.csv
	python3 m3/dadd_cases.py $(M3_BUILD)/dadd_cases.txt
	timeout $(M3_TIMEOUT) $(QEMU_M3) -kernel $< -append "$(M3_BUILD)/dadd_cases.txt"
	@echo "--- the same cases through the link-time fix (m3/dadd_audit.c, M3_DADD_FIX=1):"
	@$(MAKE) --no-print-directory $(M3_BUILD)/dadd_check_fixed.elf
	timeout $(M3_TIMEOUT) $(QEMU_M3) -kernel $(M3_BUILD)/dadd_check_fixed.elf \
	    -append "$(M3_BUILD)/dadd_cases.txt" | grep -v MISMATCH

# the audited build: libgcc's results unchanged, the d = 33 corner counted (dadd_audit.c)
m3-test: $(M3_BUILD)/test_core_audit.elf
	timeout $(M3_TIMEOUT) $(QEMU_M3) -kernel $< -append "$(VECTORS)"

# 1 instruction = 1 ns of virtual time (-icount shift=0): the SysTick counts instructions
M3_SYNTH := $(M3_BUILD)/mode_imc_n4_synthetic.csv
$(M3_SYNTH): m3/synthetic_vectors.py | $(M3_BUILD)
	python3 $< $@
M3_TIMING_VECTORS ?= vectors/p_fig5.12.csv vectors/pi_aw_fig6.8.csv vectors/imc_fig5.14.csv \
    vectors/mode_imc_delay_fig13.5.csv vectors/mode_imc_fig6.5.csv $(M3_SYNTH) \
    vectors/state_feedback_fig8.9.csv vectors/state_feedback_fig16.5.csv \
    vectors/state_feedback_fig11.21.csv vectors/crane_linearizing_fig15.16.csv
M3_TIMING_OUT ?= ../bench/results/m3-tick-$(shell date -u +%F).json
M3_TIMING_LABEL ?= $(CORE_DIR) ($(shell git rev-parse --short HEAD 2>/dev/null) + working tree)
m3-timing: $(M3_BUILD)/bench_tick.elf $(M3_SYNTH)
	timeout $(M3_TIMEOUT) $(QEMU_M3) -icount shift=0,align=off,sleep=off -kernel $< \
	    -append "$(M3_TIMING_VECTORS)" > $(M3_BUILD)/bench_tick.out; \
	    st=$$?; cat $(M3_BUILD)/bench_tick.out; test $$st -eq 0
	$(PYTHON) m3/timing_report.py $(M3_BUILD)/bench_tick.out $(M3_TIMING_OUT) \
	    --qemu "$$($(QEMU) --version | head -n1)" --gcc "$$($(ARM_CXX) --version | head -n1)" \
	    --flags "$(M3_CXXFLAGS)" --ldflags "$(M3_LDFLAGS)" --core "$(CORE_SRC)" \
	    --label "$(M3_TIMING_LABEL)"
else
m3-build m3-test m3-timing m3-dadd-check m3-dadd-audit:
	@if [ "$$CI" = "true" ]; then echo "$@: FAIL (CI=true): the ARM toolchain or QEMU is" \
	    "missing: $(M3_INSTALL)" >&2; exit 1; fi
	@echo "$@: skipped: $(M3_INSTALL)"
endif

# ---------------------------------------------------------------- sketch through the shim
# shim/ is the Arduino API on the host (SHIM_SRC: its sources besides the test).
# test_sketch.cpp includes control_lab.ino (-Ifirmware/control_lab), which includes
# "src/core/*.hpp": shim/src/core/ forwards those to the core.
SKETCH_TEST := shim/test_sketch.cpp
SKETCH_INC ?= -Ishim -Ifirmware/control_lab -I$(CORE_DIR)
SHIM_SRC ?= $(filter-out $(SKETCH_TEST),$(wildcard shim/*.cpp))
$(BUILD)/test_sketch: $(SKETCH_TEST) $(SHIM_SRC) $(wildcard shim/*.h shim/*.hpp) \
                      $(wildcard firmware/control_lab/*.ino) $(CORE_SRC) $(CORE_HDR) | $(BUILD)
	$(CXX) $(CXXFLAGS) $(SKETCH_INC) -o $@ $(SKETCH_TEST) $(SHIM_SRC) $(CORE_SRC)

# the tank rig too: its read_sensors() reports two signals (the level and x = A0/500)
$(BUILD)/test_sketch_tank: $(SKETCH_TEST) $(SHIM_SRC) $(wildcard shim/*.h shim/*.hpp) \
                           $(wildcard firmware/control_lab/*.ino) $(CORE_SRC) $(CORE_HDR) | $(BUILD)
	$(CXX) $(CXXFLAGS) -DCONTROL_LAB_RIG=kTank $(SKETCH_INC) -o $@ $(SKETCH_TEST) $(SHIM_SRC) \
	  $(CORE_SRC)

sketch-check: $(BUILD)/test_sketch $(BUILD)/test_sketch_tank
	./$(BUILD)/test_sketch
	./$(BUILD)/test_sketch_tank
