#pragma once
// Each `fge` subcommand lives in its own file and registers itself on the top-level app.
// A command's callback throws fge::Error for bad input; main() turns that into one line on
// stderr and exit status 2.

#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace fge::datasets {
struct PartSpec;
}

namespace fge::cli {

void add_grasp_command(CLI::App& app);   // cmd_grasp.cpp: depth map -> ranked grasps + overlay
void add_render_command(CLI::App& app);  // cmd_render.cpp: one scene -> synthetic sensor frame
void add_gen_command(CLI::App& app);     // cmd_gen.cpp: a dataset of piled scenes
void add_merge_command(CLI::App& app);    // cmd_merge.cpp: the shards of a dataset into one
void add_demo_command(CLI::App& app);    // cmd_demo.cpp: pile + render + grasp, the main job
void add_compare_command(CLI::App& app); // cmd_compare.cpp: every kernel against naive, identical and timed
void add_regress_command(CLI::App& app); // cmd_regress.cpp: a dataset against a golden file of grasps
void add_eval_command(CLI::App& app);    // cmd_eval.cpp: bin-clearing trials judged in simulation (Table I)

// "a,b,,c" -> {"a", "b", "c"}: a comma-separated flag value (`sep` for other lists); empty items dropped.
inline std::vector<std::string> split_list(const std::string& text, char sep = ',') {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, sep);)
    if (!item.empty()) items.push_back(item);
  return items;
}

// --parts (gen, demo, eval): part kind names with default dimensions, or .stl files (the file's
// stem names the model), each checked; cmd_gen.cpp.
std::vector<datasets::PartSpec> parts_from_flag(const std::string& text);
// The part kinds --parts takes, for help texts ("box, cylinder, nut, ..."); cmd_gen.cpp.
std::string part_kinds_text();

// A shipped gripper may be named without a path: `two_finger` -> <source>/grippers/two_finger.json.
inline std::string resolve_gripper(const std::string& name) {
  if (name.find('/') != std::string::npos || name.ends_with(".json")) return name;
  return std::string(FGE_GRIPPER_DIR) + "/" + name + ".json";
}

// A default as the help shows it (`->default_str(shown(Config{}.field))`): taken from the config
// struct a run falls back to, never retyped in the help text.
template <class T>
std::string shown(const T& value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

// The command line as typed, recorded in every output so a result says how it was made.
inline std::string& invocation() {
  static std::string line;
  return line;
}

// The same, one argument per element (argv[0] first).
inline std::vector<std::string>& arguments() {
  static std::vector<std::string> args;
  return args;
}

}  // namespace fge::cli
