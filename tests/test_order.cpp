// identify.order = "auto" (identify.hpp, choose_order): the information criterion picks the
// true order of synthetic transfers with 1, 2 and 3 poles and of specimens with 1-3 modes
// in the band.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace shakearray {
namespace {

identify::FitResult auto_transfer(const identify::SyntheticTransfer& s, identify::Domain domain, int max_order) {
  const identify::LabRecord rec = identify::synthetic_transfer_record(s);
  identify::TransferSpec t;
  t.common.input = "command";
  t.common.outputs = {"response"};
  t.common.band_lo_hz = 1.0;
  t.common.band_hi_hz = 150.0;
  t.common.segment_s = 1.0;
  t.common.domain = domain;
  return identify::choose_order(
      [&](int k) {
        t.poles = k;
        return identify::fit_transfer(rec, t);
      },
      max_order, "bic");
}

TEST(Order, AutoPicksTheTrueNumberOfPolesOfATransfer) {
  struct Case {
    bool pair;
    std::vector<double> reals;
    int poles;
  };
  for (const Case& c : {Case{false, {15.0}, 1}, Case{true, {}, 2}, Case{true, {60.0}, 3}}) {
    identify::SyntheticTransfer s;
    s.duration_s = 20.0;
    s.pole_pair = c.pair;
    s.real_poles_hz = c.reals;
    s.damping_ratio = 0.3;
    for (identify::Domain d : {identify::Domain::kFrequency, identify::Domain::kTime}) {
      SCOPED_TRACE(std::to_string(c.poles) + " poles, " + (d == identify::Domain::kTime ? "time" : "frequency") + " domain");
      // One order past the truth at least (and 1 to 3 for the one-pole transfer).
      const int max_order = std::max(3, c.poles + 1);
      const identify::FitResult r = auto_transfer(s, d, max_order);
      ASSERT_EQ(r.orders_tried.size(), static_cast<std::size_t>(max_order));
      EXPECT_EQ(r.orders_tried[0].order, 1);
      ASSERT_TRUE(r.transfer.has_value());
      EXPECT_EQ(static_cast<int>(r.transfer->poles.size()), c.poles == 1 ? 1 : c.poles == 2 ? 1 : 2)
          << "a pair counts as one entry, a real pole as one";
      int chosen = 0;
      double best = 0.0;
      for (const identify::OrderTried& t : r.orders_tried)
        if (t.note.empty() && (chosen == 0 || t.criterion < best)) {
          chosen = t.order;
          best = t.criterion;
        }
      EXPECT_EQ(chosen, c.poles);
      EXPECT_EQ(r.solve.values.size(), static_cast<std::size_t>(c.poles + 2));  // gain, poles, delay
    }
  }
}

TEST(Order, AutoPicksTheNumberOfModesOfASpecimen) {
  for (int storeys = 1; storeys <= 3; ++storeys) {
    SCOPED_TRACE(std::to_string(storeys) + " storeys");
    identify::SyntheticSpecimen s;
    s.fs_hz = 256.0;
    s.duration_s = 30.0;
    s.band_hi_hz = 60.0;
    s.storeys = storeys;
    identify::SpecimenTruth truth;
    const identify::LabRecord rec = identify::synthetic_specimen_record(s, &truth);
    ASSERT_EQ(truth.frequency_hz.size(), static_cast<std::size_t>(storeys));
    for (identify::Domain domain : {identify::Domain::kFrequency, identify::Domain::kTime}) {
      identify::ModalSpec m;
      m.common.input = "base";
      m.common.outputs = {"floor" + std::to_string(storeys)};
      m.common.band_lo_hz = 0.5;
      m.common.band_hi_hz = 50.0;
      m.common.segment_s = 4.0;
      m.common.domain = domain;
      const identify::FitResult r = identify::choose_order(
          [&](int k) {
            m.modes = k;
            return identify::fit_modal(rec, m);
          },
          storeys + 1, "bic");  // one order past the truth
      ASSERT_EQ(r.modes.size(), static_cast<std::size_t>(storeys)) << (domain == identify::Domain::kTime ? "time" : "frequency");
      for (std::size_t i = 0; i < r.modes.size(); ++i)
        EXPECT_NEAR(r.modes[i].frequency_hz, truth.frequency_hz[i], 0.01 * truth.frequency_hz[i]);
    }
  }
}

TEST(Order, NoOrderThatConvergesIsAnErrorNamingEachOrdersReason) {
  try {
    (void)identify::choose_order([](int k) -> identify::FitResult {
      throw identify::LabDataError("order " + std::to_string(k) + " refused");
    }, 2, "bic");
    ADD_FAILURE() << "no order chosen, and no error";
  } catch (const identify::LabDataError& e) {
    EXPECT_NE(std::string(e.what()).find("order 2: order 2 refused"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)identify::choose_order([](int) { return identify::FitResult{}; }, 1, "mdl"), identify::LabDataError);
}

}  // namespace
}  // namespace shakearray
