# Host build of the Control Lab firmware core (the Due sketch is built by the Arduino IDE).
#   make -C hardware test      build + run the host tests (frames, device, sims vectors)
#   make -C hardware lib       build/libcontrol_core.so for ctypes (virtual device)
#   make -C hardware vectors   regenerate vectors/ from sims (needs the project venv)
#   make -C hardware cards     regenerate firmware/core/controller_cards.hpp and the
#                              PROTOCOL.md §5 table from the sims controller cards
#   make -C hardware sketch-sources   copy core/ into the sketch folder for the Arduino IDE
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

.PHONY: all test lib vectors cards sketch-sources clean

all: test lib

$(BUILD)/test_core: $(CORE_SRC) $(TEST_SRC) $(CORE_HDR) tests/test_util.hpp | $(BUILD)
	$(CXX) $(CXXFLAGS) -I$(CORE_DIR) -o $@ $(CORE_SRC) $(TEST_SRC)

$(BUILD)/libcontrol_core.so: $(CORE_SRC) $(CORE_DIR)/c_api.cpp $(CORE_HDR) | $(BUILD)
	$(CXX) $(CXXFLAGS) -fPIC -shared -I$(CORE_DIR) -o $@ $(CORE_SRC) $(CORE_DIR)/c_api.cpp

$(BUILD):
	mkdir -p $@

test: $(BUILD)/test_core lib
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
