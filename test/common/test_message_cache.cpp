#include "clic/common/message_cache.h"

#include <gtest/gtest.h>

namespace clic {
namespace {

TEST(MessageCache, ReleasesInTimeOrderOnceEverySourceHasMovedOn) {
  MessageCache<int> cache(2, 10, 1000);
  cache.Push(0, 100, 1);
  cache.Push(0, 120, 3);
  // Source 1 has not reported yet, so it does not hold source 0 back: horizon 120 - 10.
  EXPECT_EQ(cache.Pop(), (std::vector<int>{1}));
  cache.Push(1, 110, 2);  // arrives late, with an earlier time than item 3
  cache.Push(0, 130, 4);
  EXPECT_TRUE(cache.Pop().empty());  // horizon min(130, 110) - 10 = 100
  cache.Push(1, 200, 5);
  EXPECT_EQ(cache.Pop(), (std::vector<int>{2, 3}));  // horizon min(130, 200) - 10 = 120: in time order
  EXPECT_EQ(cache.Flush(), (std::vector<int>{4, 5}));
  EXPECT_EQ(cache.Size(), 0u);
}

TEST(MessageCache, ASilentSourceStopsHoldingTheOthersBack) {
  MessageCache<int> cache(2, 0, 500);
  cache.Push(1, 0, 0);  // a LiDAR that then goes quiet
  for (int k = 1; k <= 10; ++k) cache.Push(0, 100 * k, k);
  // Source 1 is 1000 behind the newest (> stale 500): only source 0 sets the horizon.
  EXPECT_EQ(cache.Pop().size(), 11u);
}

TEST(MessageCache, EqualTimesKeepTheirArrivalOrder) {
  MessageCache<int> cache(1, 0, 1000);
  cache.Push(0, 5, 1);
  cache.Push(0, 5, 2);
  cache.Push(0, 6, 3);
  EXPECT_EQ(cache.Pop(), (std::vector<int>{1, 2, 3}));
}

TEST(MessageCache, TimeGoingBackReleasesTheOldEpochFirstThenOrdersTheNewOne) {
  MessageCache<int> cache(2, 0, 1000, 500);
  cache.Push(0, 1000, 1);
  cache.Push(1, 1010, 2);
  cache.Push(0, 1020, 3);
  EXPECT_EQ(cache.Pop(), (std::vector<int>{1, 2}));  // horizon min(1020, 1010)
  cache.Push(0, 100, 4);  // source 0 goes back by 920 (> 500): a bag played again
  EXPECT_EQ(cache.Epochs(), 1);
  cache.Push(1, 90, 5);  // source 1 follows: the same new epoch
  EXPECT_EQ(cache.Epochs(), 1);
  cache.Push(0, 110, 6);
  // The old epoch's item first (not sorted among the new, earlier times), then the new epoch up
  // to its own horizon min(110, 90).
  EXPECT_EQ(cache.Pop(), (std::vector<int>{3, 5}));
  cache.Push(1, 120, 7);
  EXPECT_EQ(cache.Pop(), (std::vector<int>{4, 6}));  // horizon min(110, 120): in time order again
  cache.Push(0, 105, 8);  // a small step back (out of order) is no new epoch
  EXPECT_EQ(cache.Epochs(), 1);
  EXPECT_EQ(cache.Size(), 2u);
  EXPECT_EQ(cache.Flush(), (std::vector<int>{8, 7}));
}

}  // namespace
}  // namespace clic
