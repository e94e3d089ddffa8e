// The CLI as a user meets it: exit codes, messages, no output on failure, --help examples.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/json.hpp"
#include "model_xml.hpp"
#include "strabo_test.hpp"

namespace fs = std::filesystem;
using strabo::test::cliPath;
using strabo::test::sourcePath;

namespace {
struct CliRun {
  int code;
  std::string err;
};
CliRun run(const std::string& args) {
  const fs::path errfile = fs::temp_directory_path() / ("strabo_cli_" + std::to_string(::getpid()) + ".err");
  const std::string cmd = cliPath() + " " + args + " > /dev/null 2> " + errfile.string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(errfile);
  std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(errfile);
  return {WEXITSTATUS(status), err};
}
fs::path tmp(const std::string& name) {
  return fs::temp_directory_path() / ("strabo_cli_" + std::to_string(::getpid()) + "_" + name);
}
const std::string kModel = sourcePath("models/normal_idealized.urdf");
}  // namespace

TEST(Cli, MalformedModelsFailWithTheirMessageAndWriteNothing) {
  using strabo::test::ModelXml;
  std::string truncated = ModelXml().str();
  truncated.resize(truncated.rfind("</robot>"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {ModelXml().set("muscle", "IO", "name", "XO").str(), "unknown muscle name 'XO'"},
      {ModelXml().erase("muscle", "LR", "relaxed_length_mm").str(), "missing required attribute 'relaxed_length_mm'"},
      {ModelXml().set("muscle", "LR", "tendon_length_mm", "-1").str(), "must be a positive finite number, got -1"},
      {ModelXml().set("muscle", "MR", "relaxed_length_mm", "0").str(), "must be a positive finite number, got 0"},
      {ModelXml().set("muscle", "LR", "insertion_mm", "12 8 0").str(), "insertion is not on the globe"},
      {ModelXml().set("muscle", "SO", "max_force_gf", "nan").str(), "is not a finite number"},
      {ModelXml().set("strabo", "", "format_version", "99").str(), "unknown format_version 99"},
      {ModelXml().eraseElement("muscle", "IO").str(), "required muscle 'IO' is missing"},
      {truncated, "is not a valid URDF document"},
  };
  const fs::path model = tmp("bad.urdf");
  for (const auto& [xml, msg] : cases) {
    std::ofstream(model) << xml;
    const fs::path out = tmp("eq.json");
    fs::remove(out);
    const CliRun r = run("equilibrium " + model.string() + " --out " + out.string());
    EXPECT_EQ(r.code, 1) << msg;
    EXPECT_NE(r.err.find(msg), std::string::npos) << msg << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << msg;
  }
  fs::remove(model);
}

TEST(Cli, StrictTurnsUnknownElementsIntoErrors) {
  const fs::path out = tmp("info.json");
  fs::remove(out);
  const fs::path model = tmp("notes.urdf");
  std::ofstream(model) << strabo::test::ModelXml().add("strabo", "", "<surgeon_notes text=\"x\"/>").str();
  CliRun r = run("info " + model.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out));
  fs::remove(out);
  r = run("info " + model.string() + " --strict --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, MissingFilesAndBadOptions) {
  const fs::path out = tmp("x.json");
  fs::remove(out);
  CliRun r = run("equilibrium /no/such/model.urdf --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot read '/no/such/model.urdf'"), std::string::npos) << r.err;
  r = run("equilibrium " + kModel + " --innervation LR=1.5 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("must lie in [0, 1]"), std::string::npos) << r.err;
  r = run("equilibrium " + kModel + " --innervation QQ=0.1 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown muscle or strand 'QQ'"), std::string::npos) << r.err;
  r = run("equilibrium " + kModel);  // --out missing
  EXPECT_EQ(r.code, 2);
  r = run("fixate " + kModel + " --gaze 10 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  r = run("no-such-command");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(out));
  r = run("equilibrium " + kModel + " --out /no/such/dir/eq.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
}

TEST(Cli, UnreachableGazeIsAnError) {
  const fs::path out = tmp("fix.json");
  fs::remove(out);
  const CliRun r = run("fixate " + kModel + " --gaze 80,0 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unreachable"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, NegativeCoordinatesInBothForms) {
  const fs::path a = tmp("a.json"), b = tmp("b.json");
  ASSERT_EQ(run("fixate " + kModel + " --gaze=-20,5 --out " + a.string()).code, 0);
  ASSERT_EQ(run("fixate " + kModel + " --gaze -20,5 --out " + b.string()).code, 0);
  const auto ja = strabo::readJsonFile(a.string()), jb = strabo::readJsonFile(b.string());
  EXPECT_EQ(ja["achieved"], jb["achieved"]);
  EXPECT_NEAR(ja["achieved"]["horizontal_deg"].get<double>(), -20.0, 0.01);
  fs::remove(a);
  fs::remove(b);
}

TEST(Cli, EquilibriumAndInfoOutputsHaveTheDocumentedFields) {
  const fs::path out = tmp("eq.json");
  ASSERT_EQ(run("equilibrium " + kModel + " --eye left --innervation LR=+0.1 --out " + out.string()).code, 0);
  const auto j = strabo::readJsonFile(out.string());
  EXPECT_EQ(j["eye"], "left");
  EXPECT_GT(j["achieved"]["horizontal_deg"].get<double>(), 3.0);  // LR abducts
  EXPECT_EQ(j["quaternion"].size(), 4u);
  EXPECT_TRUE(j["muscles"]["LR"].contains("force_gf"));
  EXPECT_TRUE(j["muscles"]["SO"].contains("length_mm"));
  EXPECT_EQ(j["pulleys"]["MR"]["position_mm"].size(), 3u);
  // Left eye: the MR pulley is on the subject's right of the left globe (+x), nasal.
  EXPECT_GT(j["pulleys"]["MR"]["position_mm"][0].get<double>(), 0.0);
  fs::remove(out);
}

TEST(Cli, EveryCommandHasHelpWithAnExample) {
  for (const std::string c : {"info", "equilibrium", "simulate", "fixate", "tonic", "scene", "fixations",
                              "saccade", "pursuit", "hess", "compare-pulleys", "pulleys", "view"}) {
    const std::string cmd = cliPath() + " " + c + " --help";
    FILE* p = popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string text;
    char buf[512];
    while (fgets(buf, sizeof buf, p)) text += buf;
    EXPECT_EQ(WEXITSTATUS(pclose(p)), 0) << c;
    EXPECT_NE(text.find("Example"), std::string::npos) << c;
  }
}

TEST(Cli, HessRejectsBadSurgeryAndWritesNothing) {
  const fs::path out = tmp("hess.json");
  fs::remove(out);
  CliRun r = run("hess " + kModel + " --palsy SO=0 --surgery right:SO:staple:5 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown operation 'staple'"), std::string::npos) << r.err;
  r = run("hess " + kModel + " --palsy CN9 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown muscle or nerve 'CN9'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // Fellow-eye surgery is only meaningful binocularly.
  r = run("fixate " + kModel + " --gaze 0,0 --surgery fellow:IR:recess:3 --out " + out.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, HessWritesTheDocumentedFields) {
  const fs::path out = tmp("hess.json"), svg = tmp("hess.svg");
  ASSERT_EQ(run("hess " + kModel + " --eye right --palsy SO=0 --out " + out.string() + " --plot " + svg.string()).code, 0);
  const auto j = strabo::readJsonFile(out.string());
  EXPECT_EQ(j["fixing_eye"], "left");
  ASSERT_EQ(j["points"].size(), 9u);
  const auto& p = j["points"][4];
  EXPECT_EQ(p["gaze"]["right_deg"], 0.0);
  EXPECT_GT(p["deviation"]["vertical_deg"].get<double>(), 1.0);  // right hypertropia
  EXPECT_TRUE(p["deviation"].contains("vertical_pd"));
  EXPECT_TRUE(fs::exists(svg));
  fs::remove(out);
  fs::remove(svg);
}

TEST(Cli, DeriveModelWritesAModelEveryCommandReadsAndRejectsBadOptions) {
  // derive-model --pulleys physiological writes a URDF that reads back physiological; the
  // pulleys command reports suspensions, couplings and bands; bad options exit non-zero and
  // write nothing.
  const fs::path m = tmp("phys.urdf"), p = tmp("pulleys.json");
  ASSERT_EQ(run("derive-model " + kModel + " --pulleys physiological --set suspension_length_mm=9 --out " + m.string()).code, 0);
  ASSERT_EQ(run("pulleys " + m.string() + " --gaze 20,0 --out " + p.string()).code, 0);
  std::ifstream in(p);
  const auto j = strabo::Json::parse(in);
  EXPECT_EQ(j["pulleys"]["LR"]["kind"], "physiological");
  EXPECT_EQ(j["suspensions"].size(), 8u);
  EXPECT_EQ(j["couplings"].size(), 4u);
  EXPECT_EQ(j["bands"].size(), 3u);
  EXPECT_LT(j["pulleys"]["LR"]["ap_travel_mm"].get<double>(), -1.0);  // moves back with its insertion
  fs::remove(m);
  fs::remove(p);
  CliRun r = run("derive-model " + kModel + " --pulleys physiological --set no_such=1 --out " + m.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown physiological option 'no_such'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(m));
  r = run("derive-model " + kModel + " --lr-sag 0.1 --out " + m.string());  // idealized model
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("LR sag needs the physiological pulley model"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(m));
  r = run("fixate " + kModel + " --pulleys springs --gaze 0,0 --out " + p.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown pulley hypothesis 'springs'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(p));
}
