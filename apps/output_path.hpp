// Output paths of the jamkit subcommands: an output never destroys an input (docs/run-file.md,
// "What jamkit never does to your files"; README, Exit codes).
//
//   apps::check_output(o.json, "--json", {{o.run, "run"}});           // before any work starts
//   apps::check_output(o.output, "-o", inputs, apps::Existing::needs_force, force);
//   apps::write_output_file("a.json", text, "--json");                // temporary + rename
//
// Every failure is a core::InputError (exit code 2) naming the flag and the path.
#pragma once

#include <string>
#include <vector>

namespace jamkit::apps {

struct NamedInput {
  std::string path;  // "" = not given
  std::string role;  // "scene", "start.from", "--analysis", ... (for the message)
};

// Whether two paths name the same existing file (same device and inode: through symlinks and
// hard links).
bool same_file(const std::string& a, const std::string& b);

// What an existing regular file at an output path means.
enum class Existing {
  replace,      // a derived output (--json, --csv, report files): replaced
  needs_force,  // a run file (generate -o): replaced only with --force
  update,       // an HDF5 file updated in place (--hist): kept, groups added
};

// Refuses, before anything is computed: an output that is the same file as one of `inputs`; a
// directory, symlink, device or FIFO at the path (only regular files are replaced); an existing
// file under Existing::needs_force without `force`; a missing, non-directory or read-only
// parent directory.
void check_output(const std::string& path, const char* flag, const std::vector<NamedInput>& inputs,
                  Existing existing = Existing::replace, bool force = false);

// Writes a text output: a temporary next to it, renamed over it once complete (a failure, a
// full disk included, leaves the old file or none, and no temporary). Refuses what
// check_output refuses about the path itself.
void write_output_file(const std::string& path, const std::string& text, const char* flag);

}  // namespace jamkit::apps
