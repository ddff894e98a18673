// Placeholder translation unit until control/ has sources of its own.
namespace lfsim::control {
const char* version() { return LFSIM_VERSION; }
}  // namespace lfsim::control
