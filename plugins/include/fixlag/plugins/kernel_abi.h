/* The kernel plug-in ABI, version 1. Pure C, so that a plug-in built with
 * another compiler (or another C++ standard library) still loads: only plain
 * C types and function pointers cross the boundary, never C++ types or
 * exceptions.
 *
 * A plug-in is a shared library exporting one function,
 *
 *     const fixlag_kernel_descriptor_v1* fixlag_kernel_plugin_v1(void);
 *
 * returning a descriptor with static storage duration. The loader checks
 * abi_version == FIXLAG_KERNEL_ABI_VERSION (the layout of these structs) and
 * refuses a plug-in whose api_version is older than the loader's
 * FIXLAG_KERNEL_API_VERSION (the semantics the loader expects).
 *
 * Lifetime: the loader never unloads a plug-in (no dlclose), so the
 * descriptor and its strings stay valid for the whole process. */
#ifndef FIXLAG_PLUGINS_KERNEL_ABI_H
#define FIXLAG_PLUGINS_KERNEL_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FIXLAG_KERNEL_ABI_VERSION 1u
#define FIXLAG_KERNEL_API_VERSION 1u
#define FIXLAG_KERNEL_ENTRY_POINT "fixlag_kernel_plugin_v1"

/* Plug-ins are built with hidden visibility; only the entry point is exported. */
#if defined(_WIN32)
#define FIXLAG_PLUGIN_EXPORT __declspec(dllexport)
#else
#define FIXLAG_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

/* Status codes returned by every function of the table. */
typedef enum fixlag_kernel_status {
  FIXLAG_KERNEL_OK = 0,
  FIXLAG_KERNEL_BAD_PARAMETER = 1, /* create(): a value out of range; message in the error buffer */
  FIXLAG_KERNEL_NUMERIC_ERROR = 2, /* the value cannot be computed */
  FIXLAG_KERNEL_INTERNAL_ERROR = 3 /* anything else (a C++ plug-in caught an exception) */
} fixlag_kernel_status;

/* Kernel family: as fixlag::KernelFamily; a plug-in is an M-estimator or a mixture. */
#define FIXLAG_KERNEL_FAMILY_M_ESTIMATOR 0u
#define FIXLAG_KERNEL_FAMILY_MIXTURE 2u

/* Flags: shape of rho at the default parameters. */
#define FIXLAG_KERNEL_FLAG_REDESCENDING 1u
#define FIXLAG_KERNEL_FLAG_CONVEX 2u
/* Without SYMMETRIC, the kernel of a one-dimensional factor receives the
   signed whitened residual (negative e included); with it, e = |W r| >= 0. */
#define FIXLAG_KERNEL_FLAG_SYMMETRIC 4u

/* One parameter of the schema. A scalar parameter has default_count = 1. */
typedef struct fixlag_kernel_parameter_v1 {
  const char* name;
  const double* default_values;
  size_t default_count;
  const char* description;
  int is_list; /* nonzero: takes any number (>= 1) of values */
} fixlag_kernel_parameter_v1;

/* The value of one parameter as passed to create(): one per schema entry, in
 * schema order, defaults already filled in by the loader. */
typedef struct fixlag_kernel_value_v1 {
  const double* values;
  size_t count;
} fixlag_kernel_value_v1;

typedef struct fixlag_kernel_descriptor_v1 {
  uint32_t abi_version; /* FIXLAG_KERNEL_ABI_VERSION the plug-in was built with */
  uint32_t api_version; /* FIXLAG_KERNEL_API_VERSION the plug-in was built with */
  const char* name;     /* registry name: lower-case letters, digits, '-', '_' */
  const char* version;
  const char* licence;
  const char* description; /* one line */
  uint32_t family;
  uint32_t flags;
  const fixlag_kernel_parameter_v1* parameters;
  size_t parameter_count;

  /* Creates a kernel instance. On failure returns a non-zero status and
   * writes a NUL-terminated message of at most error_size bytes. */
  int (*create)(const fixlag_kernel_value_v1* values, size_t value_count, void** state, char* error,
                size_t error_size);
  void (*destroy)(void* state);
  /* rho(e), rho'(e) and the IRLS weight rho'(e)/e, written to *out. */
  int (*rho)(const void* state, double e, double* out);
  int (*derivative)(const void* state, double e, double* out);
  int (*weight)(const void* state, double e, double* out);
} fixlag_kernel_descriptor_v1;

typedef const fixlag_kernel_descriptor_v1* (*fixlag_kernel_plugin_entry_v1)(void);

#ifdef __cplusplus
}
#endif

#endif /* FIXLAG_PLUGINS_KERNEL_ABI_H */
