# Standalone C example: plain cc, no Python. `make run` builds and runs it.
# OUT holds the build (and inputs.h, written from Python by the top-level `make c-example`).
CC ?= cc
OUT ?= ../build/c_example
KERNEL ?= ../generated/follower_onboard_method1
CFLAGS ?= -O2 -Wall -Wextra -Wno-unused-parameter

.PHONY: run

$(OUT)/example: main.c $(OUT)/inputs.h $(KERNEL)/follower_onboard_method1.c
	$(CC) $(CFLAGS) -I$(OUT) -I$(KERNEL) -o $@ main.c $(KERNEL)/follower_onboard_method1.c -lm

run: $(OUT)/example
	$(OUT)/example
