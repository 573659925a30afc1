# The portable C device: a host build behind a TCP shim (tests), a Cortex-M compile and size check.
#   make host       build/pendcon_shim (gcc)
#   make cortex-m   build/cortex-m/pendcon.elf and its flash / RAM (gcc-arm-none-eabi, newlib)
#   make check      compile the module alone with every warning as an error (C99, no OS headers)
CC ?= cc
LD ?= ld
ARM_CC ?= arm-none-eabi-gcc
ARM_SIZE ?= arm-none-eabi-size
BUILD ?= build
CFLAGS_COMMON = -std=c99 -Wall -Wextra -Wpedantic -Werror -O2
ARM_FLAGS = -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os -ffunction-sections \
            -fdata-sections

.PHONY: host cortex-m check clean

host: $(BUILD)/pendcon_shim

MODULE = pendcon_device.c pc_frame.c
HEADERS = pendcon_device.h pc_frame.h

$(BUILD)/pendcon_shim: $(MODULE) $(HEADERS) host/shim.c host/plant_sim.c host/plant_sim.h
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS_COMMON) -o $@ $(MODULE) host/plant_sim.c host/shim.c -lm

# the module as one relocatable object: its undefined symbols are all it needs from the C library
check: $(MODULE) $(HEADERS)
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS_COMMON) -ffreestanding -c pendcon_device.c -o $(BUILD)/pendcon_device.o
	$(CC) $(CFLAGS_COMMON) -ffreestanding -c pc_frame.c -o $(BUILD)/pc_frame.o
	$(LD) -r -o $(BUILD)/pendcon_module.o $(BUILD)/pendcon_device.o $(BUILD)/pc_frame.o

cortex-m: $(BUILD)/cortex-m/pendcon.elf
	$(ARM_SIZE) -A $<
	$(ARM_SIZE) $<

$(BUILD)/cortex-m/pendcon.elf: $(MODULE) $(HEADERS) cortex-m/board.c cortex-m/startup.c cortex-m/link.ld
	mkdir -p $(BUILD)/cortex-m
	$(ARM_CC) $(CFLAGS_COMMON) $(ARM_FLAGS) -specs=nano.specs -specs=nosys.specs -nostartfiles \
	  -Wl,--gc-sections -Wl,-T,cortex-m/link.ld \
	  -Wl,-Map,$(BUILD)/cortex-m/pendcon.map \
	  -o $@ $(MODULE) cortex-m/board.c cortex-m/startup.c -lm

clean:
	rm -rf $(BUILD)
