#include <tec/cloud/point_cloud.hpp>

#include "support/approx.hpp"

#include <catch2/catch.hpp>

TEMPLATE_TEST_CASE("PointCloud keeps attributes in step", "[cloud]", float, double) {
  tec::PointCloud<TestType> cloud;
  cloud.positions = Eigen::Matrix<TestType, 3, Eigen::Dynamic>::Random(3, 5);
  cloud.colors = tec::PointCloud<TestType>::Colors::Constant(3, 5, 200);
  cloud.set_field("heat", Eigen::Matrix<TestType, Eigen::Dynamic, 1>::LinSpaced(5, 0, 4));
  REQUIRE_NOTHROW(cloud.validate());
  CHECK_THROWS_AS(cloud.set_field("bad", Eigen::Matrix<TestType, Eigen::Dynamic, 1>(3)),
                  tec::InvalidArgument);

  const auto sub = cloud.select({4, 1});
  REQUIRE(sub.size() == 2);
  CHECK_THAT(sub.positions.col(0), tec::test::IsClose(cloud.positions.col(4), 0));
  CHECK(sub.field("heat")->values(0) == TestType(4));
  CHECK(sub.field("heat")->values(1) == TestType(1));
  CHECK(sub.colors(0, 1) == 200);
  CHECK(sub.field("missing") == nullptr);

  cloud.normals.resize(3, 2);
  CHECK_THROWS_AS(cloud.validate(), tec::InvalidArgument);
}
