// `pressrig analyze` on a DEM run file: a file written by DemRunFile with contact snapshots whose sliding
// states switch as a telegraph process of known correlation time, analysed to text and JSON; and a file with
// one snapshot, which has no correlation to give.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "dem_scene/dem_run_file.hpp"

namespace pressrig::cli {
namespace {

namespace fs = std::filesystem;

class AnalyzeDem : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ =
        fs::temp_directory_path() / ("pressrig_analyze_dem_" + std::to_string(::getpid()) + "_" +
                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }
  std::string path(const std::string& name) const { return (directory_ / name).string(); }

  // A run of `snapshots` contact snapshots 1e-4 s apart, starting at t = 2e-3 s (a continued hold), of
  // `contact_count` contacts (4000 unless given) that flip between sliding and sticking with probability
  // `flip` between snapshots.
  std::string write_run(std::size_t snapshots, double flip, std::size_t contact_count = 4000) const {
    const std::string file_path = path("run.h5");
    dem_scene::DemRunFile file(
        file_path,
        dem_scene::DemRunInfo{"telegraph", "telegraph.json", "{}", "", "test", "2026-12-22T00:00:00Z", 100,
                              1e-8, 1e-7, snapshots * 10000, 1, "strained.state.h5", "", "", 0});
    const dem::SceneCallbacks record = file.callbacks();
    std::mt19937_64 rng(5);
    std::bernoulli_distribution change(flip), half(0.5);
    std::vector<bool> sliding(contact_count);
    for (std::size_t c = 0; c < sliding.size(); ++c) sliding[c] = half(rng);
    for (std::size_t s = 0; s < snapshots; ++s) {
      const std::uint64_t step = 200000 + 10000 * s;
      const double time = 2e-3 + 1e-4 * static_cast<double>(s);
      dem::ThermoRow row{};
      row.step = step;
      row.time = time;
      row.sliding_fraction = 0.5;
      record.thermo(row);
      std::vector<dem::ContactRow> contacts;
      for (std::size_t c = 0; c < sliding.size(); ++c)
        contacts.push_back({static_cast<std::int64_t>(c + 1), static_cast<std::int64_t>(c + 5000),
                            dem::Vec3::UnitX(), dem::Vec3::UnitX(), 1e-7, sliding[c]});
      record.contacts(step, time, contacts);
      record.records_done(step);
      for (std::size_t c = 0; c < sliding.size(); ++c)
        if (change(rng)) sliding[c] = !sliding[c];
    }
    dem::SceneResult result;
    result.steps_done = 10000 * snapshots;
    file.finish(result, dem_scene::end_completed, "2026-12-22T00:00:01Z");
    return file_path;
  }

  int analyze(const Args& args, std::string& out_text, std::string& err_text) const {
    std::ostringstream out, err;
    const int code = analyze_command(args, out, err);
    out_text = out.str();
    err_text = err.str();
    return code;
  }

 private:
  fs::path directory_;
};

TEST_F(AnalyzeDem, TheSlidingCorrelationOfATelegraphProcessHasItsCorrelationTime) {
  const std::string run = write_run(30, 0.05);
  std::string out, err;
  ASSERT_EQ(analyze({run, "--json"}, out, err), exit_ok) << err;
  const nlohmann::json doc = nlohmann::json::parse(out);
  EXPECT_EQ(doc["continued_from"], "strained.state.h5");
  EXPECT_DOUBLE_EQ(doc["waiting_time_origin_s"].get<double>(), 2e-3);
  const auto& correlations = doc["sliding_correlation"];
  ASSERT_EQ(correlations.size(), 29u);
  const auto& first = correlations[0];
  EXPECT_EQ(first["waiting_time_s"].get<double>(), 0.0);
  EXPECT_EQ(first["contacts"].get<std::size_t>(), 4000u);
  EXPECT_EQ(first["points"].size(), 30u);
  EXPECT_EQ(first["points"][0]["c_normalized"].get<double>(), 1.0);
  const double tau = -1e-4 / std::log(1.0 - 2.0 * 0.05);  // the telegraph process's correlation time
  ASSERT_TRUE(first["fit"].contains("tau_f_s")) << first["fit"].dump();
  EXPECT_NEAR(first["fit"]["tau_f_s"].get<double>() / tau, 1.0, 0.08);
  EXPECT_NEAR(first["fit"]["beta"].get<double>(), 1.0, 0.08);
  EXPECT_FALSE(first["fit"]["tau_f_beyond_lags"].get<bool>());  // tau about 1e-3 s, the lags reach 3e-3
  EXPECT_NEAR(correlations[5]["waiting_time_s"].get<double>(), 5e-4, 1e-12);

  ASSERT_EQ(analyze({run}, out, err), exit_ok) << err;
  EXPECT_NE(out.find("continued from strained.state.h5"), std::string::npos) << out;
  EXPECT_NE(out.find("sliding correlation C(t, t_w)"), std::string::npos) << out;
  EXPECT_NE(out.find("t_w from the run's first row (t = 0.002 s)"), std::string::npos) << out;
}

// An impact's run: thousands of snapshots of one contact. No t_w has enough sliding contacts to fit, so none
// is correlated with every later snapshot (that gave 406 MB of JSON for the shipped 2017-snapshot impact):
// they are counted once, in JSON and in text.
TEST_F(AnalyzeDem, WaitingTimesWithTooFewSlidingContactsAreCountedOnceNotListed) {
  const std::string run = write_run(2000, 0.5, 1);
  std::string out, err;
  ASSERT_EQ(analyze({run, "--json"}, out, err), exit_ok) << err;
  EXPECT_LT(out.size(), 4000u);
  const nlohmann::json doc = nlohmann::json::parse(out);
  EXPECT_TRUE(doc["sliding_correlation"].empty());
  const auto& few = doc["too_few_sliding"];
  EXPECT_EQ(few["waiting_times"].get<std::size_t>(), 1999u);
  EXPECT_EQ(few["first_waiting_time_s"].get<double>(), 0.0);
  EXPECT_NEAR(few["last_waiting_time_s"].get<double>(), 1998 * 1e-4, 1e-9);
  EXPECT_EQ(few["most_sliding_contacts"].get<std::size_t>(), 1u);
  EXPECT_EQ(few["min_sliding_contacts"].get<std::size_t>(), 100u);
  EXPECT_NE(few["message"].get<std::string>().find("1999 t_w (0 to 0.1998 s) not correlated: at most 1 "
                                                   "contact slides at any of them, fewer than the 100 a fit "
                                                   "needs"),
            std::string::npos)
      << few.dump();

  ASSERT_EQ(analyze({run}, out, err), exit_ok) << err;
  EXPECT_EQ(out.find("not fitted"), std::string::npos) << out;
  EXPECT_EQ(out.find("t_w [s]      step"), std::string::npos) << out;  // no table without rows
  EXPECT_NE(out.find("  1999 t_w (0 to 0.1998 s) not correlated"), std::string::npos) << out;
  EXPECT_LT(std::count(out.begin(), out.end(), '\n'), 12);
}

TEST_F(AnalyzeDem, AFileThatIsNotHdf5IsAnUnreadableRunFile) {
  const std::string junk = path("junk.h5");
  std::ofstream(junk) << "not an HDF5 file\n";
  std::string out, err;
  EXPECT_EQ(analyze({junk}, out, err), exit_io_error);
  EXPECT_NE(err.find("cannot read '" + junk + "' as a run file"), std::string::npos) << err;
}

TEST_F(AnalyzeDem, ARunWithOneSnapshotHasNoCorrelationToGive) {
  const std::string run = write_run(1, 0.05);
  std::string out, err;
  ASSERT_EQ(analyze({run}, out, err), exit_ok) << err;
  EXPECT_NE(out.find("needs at least two contact snapshots (record.contacts_every); this run has 1"),
            std::string::npos)
      << out;
  ASSERT_EQ(analyze({run, "--json"}, out, err), exit_ok) << err;
  EXPECT_TRUE(nlohmann::json::parse(out)["sliding_correlation"].empty());
}

}  // namespace
}  // namespace pressrig::cli
