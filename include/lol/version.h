/* The one source of lol's version: CMake reads these three lines. */
#ifndef LOL_VERSION_H
#define LOL_VERSION_H

#define LOL_VERSION_MAJOR 0
#define LOL_VERSION_MINOR 1
#define LOL_VERSION_PATCH 0

#endif /* LOL_VERSION_H */
