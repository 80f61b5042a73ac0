// The fitting algorithms (SFA, NFA and their variants) live here once implemented.
namespace aam25d {
int fitterLibraryVersionMajor() { return 0; }
}  // namespace aam25d
