// The Slurm backend builds no shell text: a spec whose name and sbatch
// arguments hold newlines, $(...) and backquotes submits one array job whose
// task script runs exactly `pitwall-tournament --out DIR --run-task N`, and
// nothing else runs. sbatch here is a stand-in that runs the task script the
// way Slurm does (in --chdir, with SLURM_ARRAY_TASK_ID set).
#include <doctest/doctest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/textproto.h"
#include "tools/tournament/schedule.h"
#include "tools/tournament/slurm.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;
using namespace pitwall::tournament;
namespace fs = std::filesystem;

namespace {

void write_executable(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  fs::permissions(path, fs::perms::owner_all);
}

// PATH with `dir` first, for the life of the object.
struct PathFirst {
  std::string saved;
  explicit PathFirst(const std::string& dir) : saved(std::getenv("PATH") ? std::getenv("PATH") : "") {
    ::setenv("PATH", (dir + ":" + saved).c_str(), 1);
  }
  ~PathFirst() { ::setenv("PATH", saved.c_str(), 1); }
};

std::vector<std::string> lines_of(const std::string& path) {
  std::vector<std::string> out;
  std::istringstream in(read_file(path));
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

TEST_CASE("a hostile spec name or sbatch argument runs nothing: no shell text is built") {
  const fs::path dir = test::scratch_dir("pitwall-test-slurm");
  fs::create_directories(dir / "bin");
  const std::string marks = (dir / "pwned").string();
  // sbatch: records its arguments one a line, runs the script as task 3 in --chdir.
  write_executable(dir / "bin/sbatch",
                   "#!/bin/sh\n"
                   "printf '%s\\n' \"$@\" > \"$FAKE_DIR/sbatch.args\"\n"
                   "for a; do case $a in --chdir=*) cd \"${a#--chdir=}\";; esac; script=$a; done\n"
                   "SLURM_ARRAY_TASK_ID=3 sh \"$script\" > \"$FAKE_DIR/task.out\" 2>&1\n"
                   "echo 4242\n");
  // The tournament executable the task runs: records its arguments.
  write_executable(dir / "bin/self", "#!/bin/sh\nprintf '%s\\n' \"$@\" > \"$FAKE_DIR/self.args\"\n");
  ::setenv("FAKE_DIR", dir.c_str(), 1);
  PathFirst path((dir / "bin").string());

  proto::TournamentSpec spec;
  spec.set_name("evil\ntouch " + marks + "-newline\n$(touch " + marks + "-subst)`touch " + marks + "-backquote`'\"");
  for (const char* team : {"a", "b"}) {
    auto* t = spec.add_teams();
    t->set_name(team);
    t->set_controller("lane-follower");
  }
  spec.add_tracks()->set_track(PITWALL_SOURCE_DIR "/tracks/oval.track");
  spec.set_races_per_pairing(1);
  spec.add_sbatch_args("--comment=x; touch " + marks + "-arg");
  spec.add_sbatch_args("$(touch " + marks + "-arg-subst)");
  const auto schedule = make_schedule(normalise_spec(spec, dir.string()));
  const std::string out = (dir / "out").string();
  SlurmOptions opt;
  opt.out_dir = out;
  opt.self = (dir / "bin/self").string();
  CHECK(submit_array(schedule, {0}, opt) == "4242");

  for (const char* mark : {"-newline", "-subst", "-backquote", "-arg", "-arg-subst"}) {
    CAPTURE(mark);
    CHECK_FALSE(fs::exists(marks + mark));
  }
  CHECK(read_file(out + "/slurm/task.sh") == kTaskScript);
  CHECK(lines_of((dir / "self.args").string()) == std::vector<std::string>{"--out", out, "--run-task", "3"});
  const auto args = lines_of((dir / "sbatch.args").string());
  REQUIRE(args.size() == 10);
  CHECK(args[1] == "--job-name=pitwall-" + slug(spec.name()));
  CHECK(args[7] == "--comment=x; touch " + marks + "-arg");  // one argument, as written
  CHECK(args[8] == "$(touch " + marks + "-arg-subst)");
  CHECK(args[9] == out + "/slurm/task.sh");
  CHECK(lines_of((dir / "task.out").string()).empty());
}

TEST_CASE("run_command: arguments reach the program as they are, and the exit code comes back") {
  std::string output;
  CHECK(run_command({"printf", "%s|", "a b", "$(echo no)", "'"}, output) == 0);
  CHECK(output == "a b|$(echo no)|'|");
  CHECK(run_command({"sh", "-c", "echo \"$PITWALL_X\"; exit 3"}, output, {"PITWALL_X=one two"}) == 3);
  CHECK(output == "one two\n");
  CHECK(run_command({"/nonexistent/program"}, output) == -1);
  CHECK(output.find("/nonexistent/program") != std::string::npos);
}
