// What the commands do with their outputs when things go wrong (docs/reliability.md, Output): a
// full disk, an output that is an input, existing files, symlinks, concurrent runs, bad usage.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_support.hpp"
#include "omni/io/output_file.hpp"

namespace omni::test {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A 4-frame clip of warehouse-basic at 256 x 256 px (simulated once; small, so that runs on it
// take well under a second).
const fs::path& sequence() {
  static const fs::path seq = [] {
    const fs::path dir = fresh_dir("out_seq");
    const CommandResult dump = omnistereo("simulate --scenario warehouse-basic --dump-config");
    EXPECT_EQ(dump.exit_code, 0) << dump.output;
    std::string yaml = dump.output;
    const auto p = yaml.find("image_size: 1024");
    EXPECT_NE(p, std::string::npos) << yaml;
    if (p != std::string::npos) yaml.replace(p, 16, "image_size: 256");
    std::ofstream(dir / "small.yaml") << yaml;
    const CommandResult r = omnistereo("--quiet simulate --scenario " + (dir / "small.yaml").string() +
                                       " --frames 4 --out " + (dir / "seq").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir / "seq";
  }();
  return seq;
}

std::string run_args(const fs::path& out) {
  return "run --input " + sequence().string() + " --out " + out.string();
}

// Every line of a JSON Lines file parses; returns the frame indices in order.
std::vector<std::int64_t> frames_of(const fs::path& p) {
  std::vector<std::int64_t> out;
  for (const std::string& l : lines(p)) {
    EXPECT_TRUE(nlohmann::json::accept(l)) << p << ": half or bad line '" << l << "'";
    const nlohmann::json j = nlohmann::json::parse(l, nullptr, false);
    if (j.is_object()) out.push_back(j.value("frame", std::int64_t(-1)));
  }
  return out;
}

// A full disk, simulated by the file size limit (ulimit -f, in KiB; SIGXFSZ ignored so that the
// write fails with EFBIG as it would with ENOSPC): the run stops with exit 1, names the file and
// says what is missing; every line written is whole and the frames are a gap-free prefix.
TEST(OutputCli, RunStopsAndSaysWhatIsMissingWhenAFileCannotGrow) {
  const fs::path dir = fresh_dir("out_full");
  const CommandResult ok = omnistereo("--quiet " + run_args(dir / "ok"));
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  // A limit at 60 % of the larger of obstacles.jsonl and scan.jsonl: one of them fills up
  // before the last frame.
  const std::size_t largest = std::max(fs::file_size(dir / "ok" / "obstacles.jsonl"),
                                       fs::file_size(dir / "ok" / "scan.jsonl"));
  const std::size_t limit_kib = (6 * largest / 10) / 1024;
  ASSERT_GE(limit_kib, 1u) << largest;
  const std::string cmd = "-c 'ulimit -f " + std::to_string(limit_kib) + "; trap \"\" XFSZ; exec " +
                          OMNISTEREO_BIN + " " + run_args(dir / "full") + "'";
  const CommandResult r = [&] {
    CommandResult res;
    FILE* p = popen(("bash " + cmd + " 2>&1").c_str(), "r");
    std::array<char, 4096> buf;
    while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) res.output.append(buf.data(), n);
    const int status = pclose(p);
    res.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return res;
  }();
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "File too large")) << r.output;
  EXPECT_TRUE(contains(r.output, "run stopped at frame")) << r.output;
  EXPECT_TRUE(contains(r.output, "and later missing")) << r.output;
  EXPECT_FALSE(fs::exists(dir / "full" / "timing.json"));
  const auto obstacles = frames_of(dir / "full" / "obstacles.jsonl");
  const auto scan = frames_of(dir / "full" / "scan.jsonl");
  ASSERT_LT(obstacles.size(), 4u);
  for (std::size_t i = 0; i < obstacles.size(); ++i) EXPECT_EQ(obstacles[i], std::int64_t(i));
  // obstacles.jsonl is written last: each of its frames has its scan line.
  ASSERT_GE(scan.size(), obstacles.size());
  for (std::size_t i = 0; i < scan.size(); ++i) EXPECT_EQ(scan[i], std::int64_t(i));
}

TEST(OutputCli, EvaluateNeverWritesOverItsInputs) {
  const fs::path dir = fresh_dir("out_eval_in");
  ASSERT_EQ(omnistereo("--quiet " + run_args(dir / "run")).exit_code, 0);
  const fs::path pred = dir / "run" / "obstacles.jsonl";
  const std::string before = slurp(pred);
  const std::string base = "evaluate --gt " + sequence().string() + " --pred " + pred.string();
  for (const std::string& bad :
       {" --report " + pred.string(), " --force --report " + (dir / "run" / ".." / "run" / "obstacles.jsonl").string(),
        " --force --details " + pred.string(),
        " --force --report " + (sequence() / "gt" / "objects.jsonl").string(),
        " --report " + (dir / "r.json").string() + " --details " + (dir / "r.json").string()}) {
    const CommandResult r = omnistereo(base + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, "an output path other than the inputs")) << r.output;
  }
  EXPECT_EQ(slurp(pred), before);
  fs::create_symlink(pred, dir / "link.jsonl");
  EXPECT_EQ(omnistereo(base + " --force --report " + (dir / "link.jsonl").string()).exit_code, 2);
  EXPECT_EQ(slurp(pred), before);
}

TEST(OutputCli, ExistingOutputsAreReplacedOnlyWithForce) {
  const fs::path dir = fresh_dir("out_force");
  ASSERT_EQ(omnistereo("--quiet " + run_args(dir / "run")).exit_code, 0);
  const std::string eval = "evaluate --gt " + sequence().string() + " --pred " +
                           (dir / "run" / "obstacles.jsonl").string();
  std::ofstream(dir / "report.json") << "old";
  std::ofstream(dir / "details.jsonl") << "old";
  const CommandResult r = omnistereo(eval + " --report " + (dir / "report.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "--force")) << r.output;
  EXPECT_EQ(slurp(dir / "report.json"), "old");
  const CommandResult d = omnistereo(eval + " --report " + (dir / "r2.json").string() + " --details " +
                                     (dir / "details.jsonl").string());
  EXPECT_EQ(d.exit_code, 1) << d.output;
  EXPECT_EQ(slurp(dir / "details.jsonl"), "old");
  const CommandResult f = omnistereo(eval + " --force --report " + (dir / "report.json").string() +
                                     " --details " + (dir / "details.jsonl").string());
  ASSERT_EQ(f.exit_code, 0) << f.output;
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "report.json"))["frames"], 4);
  EXPECT_EQ(frames_of(dir / "details.jsonl").size(), 4u);
  // The default report beside --pred too.
  ASSERT_EQ(omnistereo(eval).exit_code, 0);
  EXPECT_EQ(omnistereo(eval).exit_code, 1);

  // disparity --out / --png.
  const cv::Mat img(48, 64, CV_8UC1, cv::Scalar(90));
  cv::imwrite((dir / "l.png").string(), img);
  cv::imwrite((dir / "r.png").string(), img);
  std::ofstream(dir / "d.pfm") << "old";
  const std::string disp = "disparity --left " + (dir / "l.png").string() + " --right " +
                           (dir / "r.png").string() + " --max-disp 16 --out " + (dir / "d.pfm").string();
  const CommandResult dr = omnistereo(disp);
  EXPECT_EQ(dr.exit_code, 1) << dr.output;
  EXPECT_TRUE(contains(dr.output, "d.pfm")) << dr.output;
  EXPECT_EQ(slurp(dir / "d.pfm"), "old");
  ASSERT_EQ(omnistereo(disp + " --force").exit_code, 0);
  EXPECT_EQ(slurp(dir / "d.pfm").substr(0, 12), "Pf\n64 48\n-1\n");
  EXPECT_EQ(fs::file_size(dir / "d.pfm"), 12u + 64 * 48 * 4);  // header, then 64 x 48 floats
  EXPECT_EQ(omnistereo("disparity --left " + (dir / "l.png").string() + " --right " + (dir / "r.png").string() +
                       " --max-disp 16 --force --out " + (dir / "l.png").string())
                .exit_code,
            2);

  // A right image of another size names its file and the flag (issue 19, trap 8).
  cv::imwrite((dir / "small.png").string(), cv::Mat(24, 32, CV_8UC1, cv::Scalar(90)));
  const CommandResult sz = omnistereo("disparity --left " + (dir / "l.png").string() + " --right " +
                                      (dir / "small.png").string() + " --max-disp 16 --out " +
                                      (dir / "sz.pfm").string());
  EXPECT_EQ(sz.exit_code, 1) << sz.output;
  EXPECT_TRUE(contains(sz.output, "small.png: '--right'")) << sz.output;
  EXPECT_TRUE(contains(sz.output, "64x48")) << sz.output;
  EXPECT_FALSE(fs::exists(dir / "sz.pfm"));

  // stereo --out: a non-empty folder is refused before any work.
  fs::create_directories(dir / "st");
  std::ofstream(dir / "st" / "summary.json") << "old";
  const fs::path left = sequence() / "left" / "000000.png", right = sequence() / "right" / "000000.png";
  const CommandResult st = omnistereo("stereo --left " + left.string() + " --right " + right.string() +
                                      " --rig " + (sequence() / "rig.yaml").string() + " --out " +
                                      (dir / "st").string());
  EXPECT_EQ(st.exit_code, 1) << st.output;
  EXPECT_TRUE(contains(st.output, "non-empty folder")) << st.output;
  EXPECT_EQ(slurp(dir / "st" / "summary.json"), "old");
}

TEST(OutputCli, NothingIsWrittenThroughSymlinks) {
  const fs::path dir = fresh_dir("out_links");
  fs::create_directories(dir / "outside");
  std::ofstream(dir / "outside" / "precious") << "keep";
  fs::create_directories(dir / "run");
  fs::create_symlink(dir / "outside" / "precious", dir / "run" / "obstacles.jsonl");
  fs::create_symlink(dir / "outside" / "precious", dir / "run" / "timing.json");
  const CommandResult r = omnistereo("--quiet " + run_args(dir / "run") + " --force");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(slurp(dir / "outside" / "precious"), "keep");
  EXPECT_FALSE(fs::is_symlink(dir / "run" / "obstacles.jsonl"));
  EXPECT_EQ(frames_of(dir / "run" / "obstacles.jsonl").size(), 4u);
  EXPECT_FALSE(fs::is_symlink(dir / "run" / "timing.json"));

  // A linked sub-folder is refused, and nothing lands outside.
  fs::remove_all(dir / "run" / "dem");
  fs::create_directory_symlink(dir / "outside", dir / "run" / "dem");
  const CommandResult d = omnistereo("--quiet " + run_args(dir / "run") + " --force");
  EXPECT_EQ(d.exit_code, 1) << d.output;
  EXPECT_TRUE(contains(d.output, "symbolic link")) << d.output;
  EXPECT_FALSE(fs::exists(dir / "outside" / "grid.json"));

  // A report.json that is a link: replaced by the report, its target untouched.
  fs::remove(dir / "run" / "dem");
  ASSERT_EQ(omnistereo("--quiet " + run_args(dir / "run") + " --force").exit_code, 0);
  fs::create_symlink(dir / "outside" / "precious", dir / "report.json");
  const CommandResult e = omnistereo("evaluate --force --gt " + sequence().string() + " --pred " +
                                     (dir / "run" / "obstacles.jsonl").string() + " --report " +
                                     (dir / "report.json").string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_EQ(slurp(dir / "outside" / "precious"), "keep");
  EXPECT_FALSE(fs::is_symlink(dir / "report.json"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "report.json"))["frames"], 4);
}

// A line with invalid UTF-8 is skipped and noted; the report is written whole (the message quoting
// the line is dumped with U+FFFD), replacing the previous one only once complete.
TEST(OutputCli, SkipBadLinesSkipsInvalidUtf8AndWritesTheReport) {
  const fs::path dir = fresh_dir("out_utf8");
  ASSERT_EQ(omnistereo("--quiet " + run_args(dir / "run")).exit_code, 0);
  {
    std::ofstream(dir / "run" / "obstacles.jsonl", std::ios::app)
        << "{\"frame\":9,\"timestamp_ns\":0,\"obstacles\":[\"\xff\xfe\"]}\n"
        << "{\"frame\":\"\xc3\x28\"}\n";
  }
  std::ofstream(dir / "report.json") << "{\"previous\": true}\n";
  const std::string eval = "evaluate --gt " + sequence().string() + " --pred " +
                           (dir / "run" / "obstacles.jsonl").string() + " --report " +
                           (dir / "report.json").string();
  const CommandResult bad = omnistereo(eval + " --force");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_EQ(slurp(dir / "report.json"), "{\"previous\": true}\n");  // not lost, not truncated
  const CommandResult r = omnistereo(eval + " --force --skip-bad-lines");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(slurp(dir / "report.json"));
  EXPECT_EQ(report["frames"], 4);
  EXPECT_EQ(slurp(dir / "report.json").find("previous"), std::string::npos);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  // run/, report.json and, when the run has window detections, the detector's curve picture.
  const std::size_t curve = report["curves"].contains("window") ? 1 : 0;
  EXPECT_EQ(curve, fs::exists(dir / "report_window_curve.png") ? 1u : 0u);
  EXPECT_EQ(names.size(), 2u + curve) << "a temporary file was left behind";
}

TEST(OutputCli, ASecondRunOnAFolderInUseFailsAtOnce) {
  const fs::path dir = fresh_dir("out_lock");
  const OutputDir held(dir / "run", false);  // as a run in progress holds it
  const CommandResult r = omnistereo("--quiet " + run_args(dir / "run") + " --force");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "another omnistereo run")) << r.output;
  EXPECT_TRUE(contains(r.output, (dir / "run").string())) << r.output;
  EXPECT_FALSE(fs::exists(dir / "run" / "obstacles.jsonl"));
}

TEST(OutputCli, OutThatIsAFileIsCalledAFile) {
  const fs::path dir = fresh_dir("out_file");
  std::ofstream(dir / "f") << "x";
  const CommandResult r = omnistereo(run_args(dir / "f"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "got a file")) << r.output;
  EXPECT_FALSE(contains(r.output, "non-empty folder")) << r.output;
  const CommandResult s = omnistereo("simulate --frames 1 --out " + (dir / "f").string());
  EXPECT_EQ(s.exit_code, 1) << s.output;
  EXPECT_TRUE(contains(s.output, "got a file")) << s.output;
}

// An image that is a symlink loop is skipped by name like any unreadable image; the others run.
TEST(OutputCli, SymlinkLoopAmongTheImagesSkipsThatFrame) {
  const fs::path dir = fresh_dir("out_loop");
  const fs::path seq = dir / "seq";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  fs::remove(seq / "left" / "000001.png");
  fs::create_symlink("000001.png", seq / "left" / "000001.png");
  const CommandResult r = omnistereo("run --input " + seq.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "frame 1 skipped")) << r.output;
  EXPECT_TRUE(contains(r.output, "left/000001.png")) << r.output;
  EXPECT_EQ(frames_of(dir / "out" / "obstacles.jsonl"), (std::vector<std::int64_t>{0, 2, 3}));
}

// A run killed at any moment leaves whole lines only.
TEST(OutputCli, AKilledRunLeavesWholeLines) {
  const fs::path dir = fresh_dir("out_kill");
  // At different moments of the run (it takes about a second): set -m so that the background
  // job does not ignore SIGINT.
  const std::pair<const char*, const char*> kills[] = {{"INT", "0.5"}, {"TERM", "0.7"}, {"KILL", "0.9"}};
  for (const auto& [sig, delay] : kills) {
    const fs::path out = dir / sig;
    const std::string cmd = std::string("bash -c 'set -m; ") + OMNISTEREO_BIN + " --quiet " + run_args(out) +
                            " & pid=$!; sleep " + delay + "; kill -" + sig + " $pid; wait $pid; true'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    if (fs::exists(out / "obstacles.jsonl")) frames_of(out / "obstacles.jsonl");
    if (fs::exists(out / "scan.jsonl")) frames_of(out / "scan.jsonl");
  }
}

}  // namespace
}  // namespace omni::test
