// HDF5 round trips of every libect file kind, and the storage properties the
// schema promises (attributes, dimension scales, chunking, compression).
#include <gtest/gtest.h>
#include <hdf5_hl.h>

#include <cmath>

#include "ect/io/calibration_file.hpp"
#include "ect/io/formats.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

// Images as stored: values inside the mask, NaN outside.
void expect_images_equal(const Eigen::MatrixXf& written, const Eigen::MatrixXf& read,
                         const std::vector<unsigned char>& mask) {
  ASSERT_EQ(read.rows(), written.rows());
  ASSERT_EQ(read.cols(), written.cols());
  long mismatches = 0, not_nan = 0;
  for (Eigen::Index f = 0; f < read.cols(); ++f)
    for (Eigen::Index p = 0; p < read.rows(); ++p) {
      if (mask[static_cast<std::size_t>(p)]) {
        if (std::memcmp(&read(p, f), &written(p, f), sizeof(float)) != 0) ++mismatches;
      } else if (!std::isnan(read(p, f))) {
        ++not_nan;
      }
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(not_nan, 0);
}

}  // namespace

TEST(UnitRecordingFile, RoundTripIsBitExact) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  const auto rec = make_recording(sensor, 300, 3);  // 300 frames: more than one chunk
  const std::string path = dir.path("rec.h5");
  write_recording(path, rec);
  const auto back = read_recording(path);
  EXPECT_EQ(back.sensor_name, rec.sensor_name);
  EXPECT_EQ(back.sensor_sha256, rec.sensor_sha256);
  EXPECT_EQ(back.electrode_count, 12);
  EXPECT_EQ(back.frame_rate_hz, rec.frame_rate_hz);
  EXPECT_TRUE(bit_equal(back.time_s, rec.time_s));
  ASSERT_EQ(back.planes.size(), 3u);
  for (int p = 0; p < 3; ++p) {
    EXPECT_EQ(back.planes[p].name, rec.planes[p].name);
    EXPECT_TRUE(bit_equal(back.planes[p].capacitance, rec.planes[p].capacitance)) << back.planes[p].name;
  }
  ASSERT_EQ(back.segments.size(), 3u);
  for (int i = 0; i < 3; ++i) {  // creation order kept, not alphabetical
    EXPECT_EQ(back.segments[i].name, rec.segments[i].name);
    EXPECT_EQ(back.segments[i].begin, rec.segments[i].begin);
    EXPECT_EQ(back.segments[i].end, rec.segments[i].end);
  }
  EXPECT_EQ(back.conditions.pressure_pa, rec.conditions.pressure_pa);
  EXPECT_EQ(back.conditions.temperature_k, rec.conditions.temperature_k);
  EXPECT_EQ(back.conditions.gas, rec.conditions.gas);
  EXPECT_EQ(back.conditions.particles, rec.conditions.particles);
  EXPECT_EQ(back.conditions.superficial_velocity_m_s, rec.conditions.superficial_velocity_m_s);
  EXPECT_EQ(back.description, rec.description);  // UTF-8 survives
  EXPECT_EQ(back.provenance, rec.provenance);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"rec.h5"});  // no temporary left
}

TEST(UnitRecordingFile, PlaneOrderIsKeptBeyondAlphabetical) {
  ScratchDir dir;
  auto sensor = thesis_sensor();
  auto rec = make_recording(sensor, 10, 3);
  rec.planes[0].name = "P10";
  rec.planes[1].name = "P2";
  rec.planes[2].name = "A";
  write_recording(dir.path("r.h5"), rec);
  const auto back = read_recording(dir.path("r.h5"));
  ASSERT_EQ(back.planes.size(), 3u);
  EXPECT_EQ(back.planes[0].name, "P10");
  EXPECT_EQ(back.planes[1].name, "P2");
  EXPECT_EQ(back.planes[2].name, "A");
}

TEST(UnitRecordingFile, AttributesAndTimeDimensionScale) {
  ScratchDir dir;
  const auto rec = make_recording(thesis_sensor(), 20, 2);
  write_recording(dir.path("rec.h5"), rec);
  const h5::Node root = h5::open_file(dir.path("rec.h5"));
  EXPECT_EQ(root.attr_string("format"), "libect-recording");
  EXPECT_EQ(root.attr_int("format_version"), 1);
  EXPECT_FALSE(root.attr_string("toolkit_version").empty());
  EXPECT_EQ(root.attr_string("created").size(), 20u);  // YYYY-MM-DDThh:mm:ssZ
  for (const char* a : {"sensor_name", "sensor_sha256", "electrode_count", "frame_rate_hz", "description", "provenance"})
    EXPECT_TRUE(root.has_attr(a)) << a;
  const h5::Node cond = root.open_group("conditions");
  for (const char* a : {"pressure_pa", "temperature_k", "gas", "particles", "superficial_velocity_m_s"})
    EXPECT_TRUE(cond.has_attr(a)) << a;
  const h5::Node time = root.open_dataset("time");
  EXPECT_EQ(time.attr_string("units"), "s");
  EXPECT_GT(H5DSis_scale(time.id()), 0);
  const h5::Node cap = root.open_dataset("planes/P1/capacitance");
  EXPECT_EQ(cap.shape(), (std::vector<hsize_t>{20, 66}));
  EXPECT_EQ(cap.attr_string("units"), "F");
  EXPECT_GT(H5DSis_attached(cap.id(), time.id(), 0), 0);
  EXPECT_EQ(H5DSis_attached(cap.id(), time.id(), 1), 0);
  // Capacitance is chunked along frames and deflated.
  h5::Id dcpl(H5Dget_create_plist(cap.id()));
  ASSERT_EQ(H5Pget_layout(dcpl.get()), H5D_CHUNKED);
  hsize_t chunk[2];
  H5Pget_chunk(dcpl.get(), 2, chunk);
  EXPECT_EQ(chunk[1], 66u);
  bool deflate = false;
  for (int i = 0; i < H5Pget_nfilters(dcpl.get()); ++i) {
    unsigned flags, cd[4];
    size_t ncd = 4;
    if (H5Pget_filter2(dcpl.get(), i, &flags, &ncd, cd, 0, nullptr, nullptr) == H5Z_FILTER_DEFLATE) {
      deflate = true;
      EXPECT_GE(cd[0], 1u);  // gzip level (kDeflateLevel in src/io/common.hpp)
    }
  }
  EXPECT_TRUE(deflate);
  // /pairs: 1-based electrode numbers in pair order.
  const auto pairs = root.open_dataset("pairs").read_all<std::int32_t>();
  ASSERT_EQ(pairs.size(), 132u);
  EXPECT_EQ(pairs[0], 1);
  EXPECT_EQ(pairs[1], 2);
  EXPECT_EQ(pairs[22], 2);   // row 11 = (2,3)
  EXPECT_EQ(pairs[23], 3);
  EXPECT_EQ(pairs[130], 11);
  EXPECT_EQ(pairs[131], 12);
  // Strings are fixed-length, NUL-terminated UTF-8 (no global heap to walk; MATLAB
  // h5readatt and h5py read them), sized to the value.
  h5::Id attr(H5Aopen(root.id(), "format", H5P_DEFAULT));
  h5::Id type(H5Aget_type(attr.get()));
  EXPECT_EQ(H5Tis_variable_str(type.get()), 0);
  EXPECT_EQ(H5Tget_strpad(type.get()), H5T_STR_NULLTERM);
  EXPECT_EQ(H5Tget_size(type.get()), std::string("libect-recording").size() + 1);
  EXPECT_EQ(H5Tget_cset(type.get()), H5T_CSET_UTF8);
  EXPECT_EQ(root.attr_string("format"), "libect-recording");
  // Every dataset carries the Fletcher32 checksum, also the small fixed-size ones.
  for (const char* d : {"pairs", "time", "planes/P1/capacitance"}) EXPECT_TRUE(root.open_dataset(d).has_checksum()) << d;
  // Segments are int64[2] attributes.
  EXPECT_EQ(root.open_group("segments").attr_ints("analysis"), (std::vector<long long>{5, 15}));
}

TEST(UnitSensitivityFile, RoundTripIsBitExactAndRebuildsSensor) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  const auto m = make_sensitivity(sensor);
  write_sensitivity(dir.path("s.h5"), m);
  const auto back = read_sensitivity(dir.path("s.h5"));
  EXPECT_EQ(back.toolkit_version, "0.0.9-test");
  EXPECT_TRUE(bit_equal(back.c_empty, m.c_empty));
  EXPECT_TRUE(bit_equal(back.c_full, m.c_full));
  EXPECT_TRUE(bit_equal(back.pair_empty, m.pair_empty));
  EXPECT_TRUE(bit_equal(back.pair_full, m.pair_full));
  EXPECT_TRUE(bit_equal(back.gas_derivative, m.gas_derivative));
  EXPECT_TRUE(bit_equal(back.raw, m.raw));
  EXPECT_TRUE(bit_equal(back.normalised, m.normalised));
  EXPECT_EQ(back.resolution.spacing_m, m.resolution.spacing_m);
  EXPECT_EQ(back.resolution.refinement, 2);
  EXPECT_EQ(back.resolution.nodes, 123456);
  EXPECT_EQ(back.resolution.radial_nodes, 96);
  EXPECT_EQ(back.resolution.angular_nodes, 1286);
  const auto& s = back.sensor;
  EXPECT_EQ(s.name, sensor.name);
  EXPECT_EQ(s.description, sensor.description);
  EXPECT_EQ(s.source, sensor.source);
  EXPECT_EQ(s.source_sha256, sensor.source_sha256);
  EXPECT_EQ(s.electrode_count, sensor.electrode_count);
  EXPECT_EQ(s.electrode_span_rad, sensor.electrode_span_rad);
  EXPECT_EQ(s.first_electrode_angle_rad, sensor.first_electrode_angle_rad);
  EXPECT_EQ(s.numbering, sensor.numbering);
  EXPECT_EQ(s.electrode_radius_m, sensor.electrode_radius_m);
  EXPECT_EQ(s.electrode_length_m, sensor.electrode_length_m);
  EXPECT_EQ(s.pipe_inner_radius_m, sensor.pipe_inner_radius_m);
  EXPECT_EQ(s.pipe_outer_radius_m, sensor.pipe_outer_radius_m);
  EXPECT_EQ(s.wall_permittivity, sensor.wall_permittivity);
  EXPECT_EQ(s.screen_radius_m, sensor.screen_radius_m);
  EXPECT_EQ(s.gap_permittivity, sensor.gap_permittivity);
  EXPECT_EQ(s.radial_guards, sensor.radial_guards);
  ASSERT_EQ(s.planes.size(), sensor.planes.size());
  for (std::size_t i = 0; i < s.planes.size(); ++i) {
    EXPECT_EQ(s.planes[i].name, sensor.planes[i].name);
    EXPECT_EQ(s.planes[i].z_m, sensor.planes[i].z_m);
  }
  EXPECT_EQ(s.grid_size, sensor.grid_size);
  EXPECT_EQ(s.pixel_rule, sensor.pixel_rule);
  EXPECT_EQ(s.empty_permittivity, sensor.empty_permittivity);
  EXPECT_EQ(s.particle_name, sensor.particle_name);
  EXPECT_EQ(s.particle_permittivity, sensor.particle_permittivity);
  EXPECT_EQ(s.packing_fraction, sensor.packing_fraction);
}

// An extrapolated matrix stores its error estimate; a single build stores none (NaN).
TEST(UnitSensitivityFile, ExtrapolatedErrorEstimateRoundTrips) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  auto m = make_sensitivity(sensor);
  write_sensitivity(dir.path("single.h5"), m);
  const auto single = read_sensitivity(dir.path("single.h5"));
  EXPECT_FALSE(single.resolution.extrapolated);
  EXPECT_TRUE(std::isnan(single.resolution.estimated_error()));
  EXPECT_EQ(h5::open_file(dir.path("single.h5")).open_group("solver").attr_string("mode"), "single");

  m.resolution.extrapolated = true;
  m.resolution.base_spacing_m = 14e-3;
  m.resolution.pair_error_empty = Eigen::VectorXd::LinSpaced(m.pair_count(), 1e-5, 4e-4);
  m.resolution.pair_error_full = Eigen::VectorXd::LinSpaced(m.pair_count(), 2e-5, 8.9e-4);
  write_sensitivity(dir.path("x.h5"), m);
  const auto back = read_sensitivity(dir.path("x.h5"));
  EXPECT_TRUE(back.resolution.extrapolated);
  EXPECT_EQ(back.resolution.base_spacing_m, 14e-3);
  EXPECT_TRUE(bit_equal(back.resolution.pair_error_empty, m.resolution.pair_error_empty));
  EXPECT_TRUE(bit_equal(back.resolution.pair_error_full, m.resolution.pair_error_full));
  EXPECT_EQ(back.resolution.estimated_error(), 8.9e-4);
  const h5::Node solver = h5::open_file(dir.path("x.h5")).open_group("solver");
  EXPECT_EQ(solver.attr_string("mode"), "extrapolated");
  EXPECT_EQ(solver.attr_double("estimated_error"), 8.9e-4);
}

TEST(UnitSensitivityFile, LayoutIsRowMajorPairsByPixels) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  const auto m = make_sensitivity(sensor);
  write_sensitivity(dir.path("s.h5"), m);
  const h5::Node root = h5::open_file(dir.path("s.h5"));
  const h5::Node raw = root.open_dataset("sensitivity/raw");
  EXPECT_EQ(raw.shape(), (std::vector<hsize_t>{66, 32, 32}));
  EXPECT_EQ(raw.attr_string("units"), "F");
  EXPECT_EQ(root.open_dataset("sensitivity/normalised").attr_string("units"), "1");
  const auto v = raw.read_all<double>();
  // Element [m][row][col] = raw(m, row*n + col).
  EXPECT_EQ(v[5 * 1024 + 7 * 32 + 9], m.raw(5, 7 * 32 + 9));
  const auto cm = root.open_dataset("capacitance/empty_matrix").read_all<double>();
  EXPECT_EQ(cm[2 * 12 + 3], m.c_empty(2, 3));  // row-major E x E
  const auto mask = root.open_dataset("mask").read_all<std::uint8_t>();
  long count = 0;
  for (auto b : mask) count += b;
  EXPECT_EQ(count, 812);
  EXPECT_EQ(root.open_group("sensor").attr_doubles("electrode_angles_rad").size(), 12u);
}

TEST(UnitCalibrationFile, RoundTripIsBitExact) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  const auto cal = make_calibration(sensor, 6);
  write_calibration(dir.path("c.h5"), cal);
  const auto back = read_calibration(dir.path("c.h5"));
  EXPECT_EQ(back.sensor_name, cal.sensor_name);
  EXPECT_EQ(back.sensor_sha256, cal.sensor_sha256);
  EXPECT_EQ(back.electrode_count, 12);
  EXPECT_EQ(back.low_pressure_pa, cal.low_pressure_pa);
  EXPECT_EQ(back.high_pressure_pa, cal.high_pressure_pa);
  EXPECT_EQ(back.low_gas_permittivity, cal.low_gas_permittivity);
  EXPECT_EQ(back.measured_at, cal.measured_at);
  EXPECT_EQ(back.provenance, cal.provenance);
  ASSERT_EQ(back.planes.size(), 6u);
  for (std::size_t p = 0; p < 6; ++p) {
    EXPECT_EQ(back.planes[p].name, cal.planes[p].name);
    EXPECT_TRUE(bit_equal(back.planes[p].c_low, cal.planes[p].c_low));
    EXPECT_TRUE(bit_equal(back.planes[p].c_high, cal.planes[p].c_high));
    EXPECT_TRUE(bit_equal(back.planes[p].noise_low, cal.planes[p].noise_low));
    EXPECT_TRUE(bit_equal(back.planes[p].noise_high, cal.planes[p].noise_high));
  }
}

TEST(UnitCalibrationFile, UnknownNoiseIsStoredAsZero) {
  ScratchDir dir;
  auto cal = make_calibration(thesis_sensor(), 1);
  cal.planes[0].noise_low.resize(0);
  write_calibration(dir.path("c.h5"), cal);
  const auto back = read_calibration(dir.path("c.h5"));
  ASSERT_EQ(back.planes[0].noise_low.size(), 66);
  EXPECT_EQ(back.planes[0].noise_low.cwiseAbs().maxCoeff(), 0.0);
}

TEST(UnitTomogramFile, RoundTripKeepsMaskedPixelsAndPutsNanOutside) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  const auto t = make_tomogram(sensor, 150, 2);  // 150 frames: three chunks of 64
  write_tomogram(dir.path("t.h5"), t);
  const auto back = read_tomogram(dir.path("t.h5"));
  EXPECT_EQ(back.sensor_name, t.sensor_name);
  EXPECT_EQ(back.sensor_sha256, t.sensor_sha256);
  EXPECT_EQ(back.grid_size, 32);
  EXPECT_EQ(back.mask, t.mask);
  EXPECT_TRUE(bit_equal(back.time_s, t.time_s));
  EXPECT_EQ(back.frame_rate_hz, t.frame_rate_hz);
  EXPECT_EQ(back.method, t.method);
  EXPECT_EQ(back.parameters_json, t.parameters_json);
  EXPECT_EQ(back.model, t.model);
  EXPECT_EQ(back.packing_fraction, t.packing_fraction);
  EXPECT_EQ(back.calibration_source, t.calibration_source);
  EXPECT_EQ(back.sensitivity_source, t.sensitivity_source);
  EXPECT_EQ(back.recording_source, t.recording_source);
  EXPECT_EQ(back.pressure_pa, t.pressure_pa);
  EXPECT_EQ(back.provenance, t.provenance);
  ASSERT_EQ(back.planes.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(back.planes[k].name, t.planes[k].name);
    expect_images_equal(t.planes[k].permittivity, back.planes[k].permittivity, t.mask);
    expect_images_equal(t.planes[k].porosity, back.planes[k].porosity, t.mask);
    EXPECT_EQ(back.planes[k].frame_flags, t.planes[k].frame_flags);
    EXPECT_EQ(back.planes[k].range.out_of_range, t.planes[k].range.out_of_range);
    EXPECT_EQ(back.planes[k].range.below, t.planes[k].range.below);
    EXPECT_EQ(back.planes[k].range.converted, t.planes[k].range.converted);
  }
}

TEST(UnitTomogramFile, ImagesAreChunkedAlongTimeAndDeflated) {
  ScratchDir dir;
  write_tomogram(dir.path("t.h5"), make_tomogram(thesis_sensor(), 70, 1));
  const h5::Node root = h5::open_file(dir.path("t.h5"));
  const h5::Node time = root.open_dataset("time");
  EXPECT_GT(H5DSis_scale(time.id()), 0);
  for (const char* d : {"planes/P1/permittivity", "planes/P1/porosity"}) {
    const h5::Node ds = root.open_dataset(d);
    EXPECT_EQ(ds.shape(), (std::vector<hsize_t>{70, 32, 32}));
    h5::Id type(H5Dget_type(ds.id()));
    EXPECT_GT(H5Tequal(type.get(), H5T_IEEE_F32LE), 0);
    h5::Id dcpl(H5Dget_create_plist(ds.id()));
    ASSERT_EQ(H5Pget_layout(dcpl.get()), H5D_CHUNKED) << d;
    hsize_t chunk[3];
    ASSERT_EQ(H5Pget_chunk(dcpl.get(), 3, chunk), 3);
    EXPECT_EQ(chunk[0], 64u);
    EXPECT_EQ(chunk[1], 32u);
    EXPECT_EQ(chunk[2], 32u);
    bool deflate = false;
    for (int i = 0; i < H5Pget_nfilters(dcpl.get()); ++i)
      if (H5Pget_filter2(dcpl.get(), i, nullptr, nullptr, nullptr, 0, nullptr, nullptr) == H5Z_FILTER_DEFLATE)
        deflate = true;
    EXPECT_TRUE(deflate) << d;
    EXPECT_GT(H5DSis_attached(ds.id(), time.id(), 0), 0) << d;
  }
  const h5::Node flags = root.open_dataset("planes/P1/frame_flags");
  h5::Id ftype(H5Dget_type(flags.id()));
  EXPECT_GT(H5Tequal(ftype.get(), H5T_STD_U8LE), 0);
  EXPECT_EQ(root.open_group("planes/P1").attr_int("out_of_range_values"), 4321);
  EXPECT_NO_THROW(root.attr_string("parameters"));
}

TEST(InvariantTomogramFile, PartialFrameReadEqualsSliceOfFullRead) {
  ScratchDir dir;
  const auto t = make_tomogram(thesis_sensor(), 200, 2);
  write_tomogram(dir.path("t.h5"), t);
  const auto full = read_tomogram(dir.path("t.h5"));
  for (auto [b, e] : {std::pair<long, long>{0, 200}, {63, 65}, {100, 101}, {5, 190}, {128, 200}}) {
    const auto part = read_tomogram_frames(dir.path("t.h5"), "P2", b, e);
    ASSERT_EQ(part.planes.size(), 1u);
    const auto& p = part.planes[0];
    EXPECT_EQ(p.name, "P2");
    ASSERT_EQ(p.permittivity.cols(), e - b);
    EXPECT_TRUE(bit_equal(part.time_s, full.time_s.segment(b, e - b)));
    const Eigen::MatrixXf fp = full.planes[1].permittivity.middleCols(b, e - b);
    const Eigen::MatrixXf fq = full.planes[1].porosity.middleCols(b, e - b);
    // memcmp: NaN outside the mask compares equal bitwise.
    EXPECT_EQ(std::memcmp(p.permittivity.data(), fp.data(), sizeof(float) * fp.size()), 0) << b << "," << e;
    EXPECT_EQ(std::memcmp(p.porosity.data(), fq.data(), sizeof(float) * fq.size()), 0) << b << "," << e;
    EXPECT_EQ(p.frame_flags, std::vector<unsigned char>(full.planes[1].frame_flags.begin() + b,
                                                        full.planes[1].frame_flags.begin() + e));
    EXPECT_EQ(p.range.out_of_range, full.planes[1].range.out_of_range);
    EXPECT_EQ(part.mask, full.mask);
  }
}

TEST(BadInputTomogramFile, PartialReadRejectsBadRangeAndUnknownPlane) {
  ScratchDir dir;
  write_tomogram(dir.path("t.h5"), make_tomogram(thesis_sensor(), 10, 1));
  EXPECT_THROW(read_tomogram_frames(dir.path("t.h5"), "P1", 5, 5), OptionError);
  EXPECT_THROW(read_tomogram_frames(dir.path("t.h5"), "P1", -1, 5), OptionError);
  EXPECT_THROW(read_tomogram_frames(dir.path("t.h5"), "P1", 0, 11), OptionError);
  try {
    read_tomogram_frames(dir.path("t.h5"), "P7", 0, 5);
    FAIL() << "no throw";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("P7"), std::string::npos);
  }
}

TEST(UnitTomogramFile, HeaderReadHasMetadataWithoutImages) {
  ScratchDir dir;
  write_tomogram(dir.path("t.h5"), make_tomogram(thesis_sensor(), 10, 2));
  const auto h = read_tomogram_header(dir.path("t.h5"));
  EXPECT_EQ(h.time_s.size(), 10);
  ASSERT_EQ(h.planes.size(), 2u);
  EXPECT_EQ(h.planes[1].name, "P2");
  EXPECT_EQ(h.planes[1].range.out_of_range, 4322);
  EXPECT_EQ(h.planes[1].permittivity.size(), 0);
}

TEST(UnitFormats, DetectsKindAndEnumNamesRoundTrip) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_recording(dir.path("r.h5"), make_recording(sensor, 8, 1));
  write_calibration(dir.path("c.h5"), make_calibration(sensor, 1));
  EXPECT_EQ(detect_file_kind(dir.path("r.h5")), FileKind::kRecording);
  EXPECT_EQ(detect_file_kind(dir.path("c.h5")), FileKind::kCalibration);
  for (const auto& [k, name] : kFileKindNames) EXPECT_EQ(file_kind_from_string(to_string(k)), k);
  EXPECT_THROW(file_kind_from_string("image"), OptionError);
}

TEST(UnitHdf5, ReadsFixedLengthStringsAsWrittenByMatlab) {
  ScratchDir dir;
  h5::silence_error_stack();
  {
    h5::Id f(H5Fcreate(dir.path("m.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    h5::Id type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type.get(), 8);
    H5Tset_strpad(type.get(), H5T_STR_SPACEPAD);
    h5::Id scalar(H5Screate(H5S_SCALAR));
    h5::Id a(H5Acreate2(f.get(), "gas", type.get(), scalar.get(), H5P_DEFAULT, H5P_DEFAULT));
    H5Awrite(a.get(), type.get(), "argon   ");
    const hsize_t two = 2;
    h5::Id space(H5Screate_simple(1, &two, nullptr));
    h5::Id b(H5Acreate2(f.get(), "names", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
    H5Awrite(b.get(), type.get(), "P1      lower   ");
  }
  const h5::Node root = h5::open_file(dir.path("m.h5"));
  EXPECT_EQ(root.attr_string("gas"), "argon");
  EXPECT_EQ(root.attr_strings("names"), (std::vector<std::string>{"P1", "lower"}));
  EXPECT_THROW(root.attr_double("gas"), DataError);
  EXPECT_THROW(root.attr_string("names"), DataError);  // two elements, one expected
  EXPECT_TRUE(root.has("/"));
  EXPECT_FALSE(root.has("planes/P1"));
}

TEST(UnitRecordingFile, EmptyRecordingRoundTrips) {
  ScratchDir dir;
  auto rec = make_recording(thesis_sensor(), 0, 1);
  rec.segments.clear();
  write_recording(dir.path("r.h5"), rec);
  const auto back = read_recording(dir.path("r.h5"));
  EXPECT_EQ(back.frame_count(), 0);
  ASSERT_EQ(back.planes.size(), 1u);
  EXPECT_EQ(back.planes[0].capacitance.rows(), 66);
  EXPECT_EQ(back.planes[0].capacitance.cols(), 0);
}
