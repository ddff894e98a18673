namespace lfsim::vision {
const char* version() { return LFSIM_VERSION; }
}  // namespace lfsim::vision
