# Build the exported controller: `make` gives ./main (the example loop), `make lib` the static
# library libemran.a to link into your own loop. Keep -ffp-contract=off and never add
# -ffast-math: the library reproduces the Python's arithmetic in IEEE double.
CC ?= cc
CFLAGS ?= @CFLAGS@
LDLIBS = -lm

OBJS = emran_net.o emran_smc.o

main: main.o $(OBJS)
	$(CC) $(CFLAGS) -o $@ main.o $(OBJS) $(LDLIBS)

lib: libemran.a

libemran.a: $(OBJS)
	$(AR) rcs $@ $(OBJS)

%.o: %.c emran.h
	$(CC) $(CFLAGS) -c $< -o $@

main.o: main.c emran_model.h emran.h

clean:
	rm -f main main.o $(OBJS) libemran.a

.PHONY: lib clean
