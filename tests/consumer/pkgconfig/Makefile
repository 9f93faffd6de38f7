# An outside project that knows lol only through pkg-config: plain make, no CMake.
#   make -f tests/consumer/pkgconfig/Makefile SRCDIR=tests/consumer PKG_CONFIG_PATH=<prefix>/lib/pkgconfig run
# builds the C and the C++ consumer against liblol.so, and both again fully static
# (pkg-config --static adds Libs.private: threads, the C++ standard library, libm).
SRCDIR ?= ..
PKG_CONFIG ?= pkg-config
CFLAGS ?= -O2 -Wall -Wextra -Werror
CXXFLAGS ?= -O2 -Wall -Wextra -Werror

LOL_VERSION := $(shell $(PKG_CONFIG) --modversion lol)
ifeq ($(LOL_VERSION),)
$(error pkg-config finds no lol: set PKG_CONFIG_PATH to <prefix>/lib/pkgconfig)
endif
LOL_CFLAGS := $(shell $(PKG_CONFIG) --cflags lol) -DLOL_CONSUMER_PACKAGE_VERSION='"$(LOL_VERSION)"'
LOL_LIBS := $(shell $(PKG_CONFIG) --libs lol)
LOL_STATIC_LIBS := $(shell $(PKG_CONFIG) --static --libs lol)
LOL_LIBDIR := $(shell $(PKG_CONFIG) --variable=libdir lol)

PROGRAMS := consumer_c consumer_cxx consumer_c_static consumer_cxx_static

all: $(PROGRAMS)

consumer_c: $(SRCDIR)/c/main.c
	$(CC) -std=c99 $(CFLAGS) $(LOL_CFLAGS) -o $@ $< $(LOL_LIBS)

consumer_cxx: $(SRCDIR)/cxx/main.cpp
	$(CXX) -std=c++17 $(CXXFLAGS) $(LOL_CFLAGS) -o $@ $< $(LOL_LIBS)

consumer_c_static: $(SRCDIR)/c/main.c
	$(CC) -std=c99 $(CFLAGS) $(LOL_CFLAGS) -static -o $@ $< $(LOL_STATIC_LIBS)

consumer_cxx_static: $(SRCDIR)/cxx/main.cpp
	$(CXX) -std=c++17 $(CXXFLAGS) $(LOL_CFLAGS) -static -o $@ $< $(LOL_STATIC_LIBS)

# liblol.so is found at run time through LD_LIBRARY_PATH (not needed once lol is in /usr).
run: all
	LD_LIBRARY_PATH=$(LOL_LIBDIR) ./consumer_c
	LD_LIBRARY_PATH=$(LOL_LIBDIR) ./consumer_cxx
	./consumer_c_static
	./consumer_cxx_static

clean:
	rm -f $(PROGRAMS)

.PHONY: all run clean
