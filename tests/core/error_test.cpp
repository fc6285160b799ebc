#include <tec/core/core.hpp>

#include <catch2/catch.hpp>

#include <string>

TEST_CASE("ParseError names the file, the place and what was expected") {
  const tec::ParseError e("scan.ply", "line 7", "expected 'end_header'");
  CHECK(std::string(e.what()) == "scan.ply:line 7: expected 'end_header'");
  CHECK(e.file() == "scan.ply");
  CHECK(e.where() == "line 7");
  CHECK_THROWS_AS(throw e, tec::Error);
}

TEST_CASE("RealScalar accepts floating types and rejects integers") {
  STATIC_REQUIRE(tec::RealScalar<float>);
  STATIC_REQUIRE(tec::RealScalar<double>);
  STATIC_REQUIRE_FALSE(tec::RealScalar<int>);
}
