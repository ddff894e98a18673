// frames.csv: the header row and values that read back exactly.
#include "lfsim/control/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace lfsim::control {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

TEST(FramesCsv, HeaderAndRowsReadBack) {
  FrameRecord seen;
  seen.t = 0.1;
  seen.found = true;
  seen.visible = true;
  seen.det_u = 79.23195333652426;
  seen.controller_state = "tracking";
  seen.follower.theta = 1.5707963705062866;
  FrameRecord lost = seen;
  lost.found = false;
  lost.det_u = std::numeric_limits<double>::quiet_NaN();
  lost.controller_state = "coasting";

  std::stringstream csv(frames_csv({seen, lost}));
  std::string header, row1, row2, extra;
  std::getline(csv, header);
  std::getline(csv, row1);
  std::getline(csv, row2);
  EXPECT_FALSE(std::getline(csv, extra));
  EXPECT_EQ(header,
            "t,true_x,true_y,meas_x,meas_y,det_u,det_v,true_u,true_v,found,cmd_v,cmd_omega,"
            "est_x,est_y,visible,controller_state,leader_x,leader_y,leader_theta,follower_x,"
            "follower_y,follower_theta");
  const std::vector<std::string> names = split(header), a = split(row1), b = split(row2);
  ASSERT_EQ(a.size(), names.size());
  ASSERT_EQ(b.size(), names.size());
  EXPECT_EQ(std::stod(a[0]), 0.1);
  EXPECT_EQ(std::stod(a[5]), seen.det_u);  // shortest round-trip text: exact
  EXPECT_EQ(a[9], "1");
  EXPECT_EQ(a[15], "tracking");
  EXPECT_EQ(std::stod(a[21]), seen.follower.theta);
  EXPECT_EQ(b[5], "");  // NaN: an empty field
  EXPECT_EQ(b[9], "0");
  EXPECT_EQ(b[15], "coasting");
}

}  // namespace
}  // namespace lfsim::control
