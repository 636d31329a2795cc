// HAL interface sanity: FrameBuffer layout arithmetic and the capacity check.
#include <catch2/catch.hpp>

#include "hal/interfaces/hal.h"

using namespace kestrel::hal;

TEST_CASE("FrameBuffer lays out grey and 4:2:0 planes inside its capacity", "[hal]") {
  StaticFrameBuffer<64, 48, true> buf;
  REQUIRE(buf.capacity() == 64u * 48u + 2u * 32u * 24u);
  REQUIRE(buf.layout(63, 47, ChromaLayout::kI420));
  const FrameView& v = buf.view();
  REQUIRE(v.valid());
  REQUIRE(v.stride == 63);
  REQUIRE(v.u == v.y + 63 * 47);
  REQUIRE(v.v == v.u + 32 * 24);
  REQUIRE(v.chroma_stride == 32);
  REQUIRE(buf.layout(64, 48, ChromaLayout::kNv12));
  REQUIRE(buf.view().v == nullptr);
  REQUIRE(buf.view().chroma_stride == 64);
  REQUIRE_FALSE(buf.layout(65, 48, ChromaLayout::kI420));  // 4704 > 4608 bytes
  REQUIRE_FALSE(buf.layout(97, 48, ChromaLayout::kNone));
  REQUIRE_FALSE(buf.layout(0, 48, ChromaLayout::kNone));
  REQUIRE(buf.view().width == 64);  // unchanged after a refused layout
}

TEST_CASE("A grey-only FrameBuffer drops chroma", "[hal]") {
  StaticFrameBuffer<32, 32> buf;
  REQUIRE(buf.layout(32, 32, ChromaLayout::kI420));
  REQUIRE(buf.view().chroma == ChromaLayout::kNone);
  REQUIRE(buf.view().u == nullptr);
  REQUIRE_FALSE(buf.fits(33, 32, ChromaLayout::kNone));
}
