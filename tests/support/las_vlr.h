#pragma once

// Test helper: a copy of a LAS file with one more VLR, for CRS records the
// shipped samples lack.

#include <cstdint>
#include <cstring>
#include <string>

namespace vantage::testing {

// `las` with a LASF_Projection VLR of `record_id` holding `data` inserted
// right after the public header (LAS 1.2-1.4 header layout: header size at
// byte 94, offset to point data at 96, VLR count at 100). `data` is written
// as given (no NUL added).
inline std::string WithProjectionVlr(const std::string& las, uint16_t record_id,
                                     const std::string& data) {
  uint16_t header_size = 0;
  uint32_t offset = 0, count = 0;
  std::memcpy(&header_size, las.data() + 94, 2);
  std::memcpy(&offset, las.data() + 96, 4);
  std::memcpy(&count, las.data() + 100, 4);
  std::string vlr(54, '\0');
  std::memcpy(vlr.data() + 2, "LASF_Projection", 15);
  const auto length = static_cast<uint16_t>(data.size());
  std::memcpy(vlr.data() + 18, &record_id, 2);
  std::memcpy(vlr.data() + 20, &length, 2);
  vlr += data;
  std::string out = las.substr(0, header_size) + vlr + las.substr(header_size);
  offset += static_cast<uint32_t>(vlr.size());
  ++count;
  std::memcpy(out.data() + 96, &offset, 4);
  std::memcpy(out.data() + 100, &count, 4);
  return out;
}

// NAD83(HARN) / Oregon GIC Lambert (ft) as ESRI software writes it (ESRI's
// names; parameters of the Oregon Statewide Lambert definition: LCC 2SP,
// parallels 43 and 45.5 N, origin 41.75 N 120.5 W, false easting 400 km =
// 1312335.958 international feet): the CRS of PDAL's autzen-thin.las,
// whose shipped copy carries no CRS record.
inline constexpr char kEsriOregonLambertFt[] =
    R"(PROJCS["NAD_1983_HARN_Oregon_Statewide_Lambert_Feet_Intl",)"
    R"(GEOGCS["GCS_North_American_1983_HARN",)"
    R"(DATUM["D_North_American_1983_HARN",)"
    R"(SPHEROID["GRS_1980",6378137.0,298.257222101]],)"
    R"(PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],)"
    R"(PROJECTION["Lambert_Conformal_Conic"],)"
    R"(PARAMETER["False_Easting",1312335.958005249],)"
    R"(PARAMETER["False_Northing",0.0],)"
    R"(PARAMETER["Central_Meridian",-120.5],)"
    R"(PARAMETER["Standard_Parallel_1",43.0],)"
    R"(PARAMETER["Standard_Parallel_2",45.5],)"
    R"(PARAMETER["Latitude_Of_Origin",41.75],UNIT["Foot",0.3048]])";

}  // namespace vantage::testing
