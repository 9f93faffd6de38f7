/* The one export macro of lol: the shared library exports only what is marked LOL_API. */
#ifndef LOL_EXPORT_H
#define LOL_EXPORT_H

#if defined(_WIN32)
#if defined(LOL_BUILDING_LIBRARY)
#define LOL_API __declspec(dllexport)
#else
#define LOL_API
#endif
#elif defined(__GNUC__)
#define LOL_API __attribute__((visibility("default")))
#else
#define LOL_API
#endif

#endif /* LOL_EXPORT_H */
