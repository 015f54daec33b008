// Malformed inputs of every reader other than the problem file (tests/data/bad_problems/ has those):
// Riccati inputs, learning problems, logs and torque profiles. Each must be refused with an InputError
// that names the file (and the line or key) and the offending value — never read silently, never an
// internal error. Every case here was accepted, or was an internal error, before issue #14.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "flexarm/core/error.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/learning_job/learn_problem.hpp"
#include "flexarm/riccati_job/riccati_input.hpp"

#include "test_support.hpp"

namespace flexarm {
namespace {

enum class Reader { kRiccati, kLearn, kLog, kTorque };

struct BadInput {
  const char* name;  ///< test name and file stem
  Reader reader;
  const char* text;
  std::vector<std::string> expected;  ///< substrings of the message (besides the file name)
};

void read(Reader r, const std::string& path) {
  switch (r) {
    case Reader::kRiccati: load_riccati_input(path); break;
    case Reader::kLearn: load_learn_problem(path); break;
    case Reader::kLog: read_csv_columns(path, {"t", "tau1"}); break;
    case Reader::kTorque: read_torque_profile(path); break;
  }
}

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, IsRefusedNamingTheFileAndTheValue) {
  const auto& c = GetParam();
  const char* ext = c.reader == Reader::kLog || c.reader == Reader::kTorque ? ".csv"
                    : c.reader == Reader::kRiccati                          ? ".json"
                                                                            : ".yaml";
  const auto dir = testing::scratch(std::string("bad_input_") + c.name);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / (std::string(c.name) + ext)).string();
  std::ofstream(path, std::ios::binary) << c.text;
  try {
    read(c.reader, path);
    FAIL() << c.name << ": accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    for (const auto& s : c.expected) EXPECT_NE(msg.find(s), std::string::npos) << "missing '" << s << "' in: " << msg;
  }
}


INSTANTIATE_TEST_SUITE_P(
    Readers, BadInputTest,
    ::testing::Values(
        // Riccati inputs (JSON or YAML with A, B, Q, R)
        // Issue #31: the problem reader's strictness (a key twice, a second document, octal, hex, a
        // kind that contradicts time_domain, an alias bomb).
        BadInput{"riccati_duplicate_key", Reader::kRiccati,
                 R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]], "R": [[2]]})",
                 {"key 'R' appears twice"}},
        BadInput{"riccati_second_document", Reader::kRiccati,
                 "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n---\nR: [[2]]\n",
                 {"a second YAML document"}},
        BadInput{"riccati_octal", Reader::kRiccati,
                 "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[010, 0], [0, 1]]\nR: [[1]]\n", {"Q[0][0]", "leading zero"}},
        BadInput{"riccati_hex", Reader::kRiccati,
                 "A: [[0, 1], [0, 0]]\nB: [[0], [0x1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n", {"B[1][0]", "0x1"}},
        BadInput{"riccati_kind_conflict", Reader::kRiccati,
                 "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\nkind: continuous\n"
                 "time_domain: discrete\n",
                 {"time_domain", "contradicts kind"}},
        BadInput{"riccati_kind_names_the_key", Reader::kRiccati,
                 "A: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\nkind: dare\n", {"key 'kind'", "dare"}},
        BadInput{"riccati_alias_bomb", Reader::kRiccati,
                 "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                 "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
                 "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]\n",
                 {"aliases expand"}},
        BadInput{"riccati_x_known_wrong_size", Reader::kRiccati,
                 R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]], "X_known": [[1]]})",
                 {"X_known", "1x1, expected 2x2"}},
        BadInput{"riccati_unknown_key", Reader::kRiccati,
                 R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]], "dicount": 0.9})",
                 {":1:", "unknown key 'dicount'"}},
        BadInput{"riccati_discount_rate_text", Reader::kRiccati,
                 R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]], "discount_rate": "x"})",
                 {"discount_rate", "must be a number"}},
        BadInput{"riccati_discount_rate_negative", Reader::kRiccati,
                 R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]], "discount_rate": -2})",
                 {"discount_rate", "-2"}},
        BadInput{"riccati_q_not_symmetric", Reader::kRiccati,
                 R"({"A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 2], [0, 1]], "R": [[1]]})",
                 {"Q is not symmetric", "= 2"}},
        BadInput{"riccati_r_not_symmetric", Reader::kRiccati,
                 R"({"A": [[0, 0], [0, 0]], "B": [[1, 0], [0, 1]], "Q": [[1, 0], [0, 1]], "R": [[1, 0.5], [0, 1]]})",
                 {"R is not symmetric", "0.5"}},
        BadInput{"riccati_entry_beyond_1e100", Reader::kRiccati,
                 R"({"A": [[1e308, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})",
                 {"A has an entry of magnitude 1e+308", "1e100"}},
        BadInput{"riccati_name_not_text", Reader::kRiccati,
                 R"({"name": {"a": 1}, "A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})",
                 {":1:", "key 'name'", "must be a string"}},
        BadInput{"riccati_ragged_rows", Reader::kRiccati,
                 R"({"A": [[0, 1], [0]], "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})",
                 {"key 'A' row 1", "has 1 entries, expected 2"}},
        BadInput{"riccati_not_utf8", Reader::kRiccati,
                 "{\"name\": \"a\xC3\x28\", \"A\": [[0]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[1]]}",
                 {":1:12:", "not valid UTF-8", "0xC3"}},
        BadInput{"riccati_overlong_utf8", Reader::kRiccati,
                 "{\"name\": \"\xC0\xAF\", \"A\": [[0]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[1]]}",
                 {"not valid UTF-8", "0xC0"}},
        BadInput{"riccati_surrogate_utf8", Reader::kRiccati,
                 "{\"name\": \"\xED\xA0\x80\", \"A\": [[0]], \"B\": [[1]], \"Q\": [[1]], \"R\": [[1]]}",
                 {"not valid UTF-8", "0xED"}},
        // Learning problems
        BadInput{"learn_q_not_symmetric", Reader::kLearn,
                 "name: x\nA: [[0, 1], [0, 0]]\nB: [[0], [1]]\nQ: [[1, 2], [0, 1]]\nR: [[1]]\n",
                 {"Q is not symmetric"}},
        BadInput{"learn_entry_beyond_1e100", Reader::kLearn,
                 "name: x\nA: [[0, 1], [0, 0]]\nB: [[0], [1e200]]\nQ: [[1, 0], [0, 1]]\nR: [[1]]\n",
                 {"B has an entry of magnitude 1e+200"}},
        BadInput{"learn_not_utf8", Reader::kLearn, "name: \"\xFF\"\nA: [[0]]\nB: [[1]]\nQ: [[1]]\nR: [[1]]\n",
                 {":1:8:", "not valid UTF-8", "0xFF"}},
        // Logs (identify) and torque profiles (simulate --torque)
        BadInput{"log_row_too_long", Reader::kLog, "t,tau1,tau2\n0,1,2\n0.1,1,2,3\n",
                 {":3:", "4 cells in this row, the header has 3"}},
        BadInput{"log_row_too_short", Reader::kLog, "t,tau1,tau2\n0,1,2\n0.1,1\n",
                 {":3:", "2 cells in this row, the header has 3"}},
        BadInput{"log_trailing_comma", Reader::kLog, "t,tau1,tau2\n0,1,2,\n", {":2:", "4 cells"}},
        BadInput{"log_header_not_utf8", Reader::kLog, "t,tau1,\xE2\x82\n0,1,2\n", {"not valid UTF-8", "0xE2"}},
        BadInput{"torque_negative_start", Reader::kTorque, "t,tau1,tau2\n-1,0,0\n1,0,0\n",
                 {":2:", "starts at t = -1", "t >= 0"}},
        BadInput{"torque_row_too_long", Reader::kTorque, "t,tau1,tau2\n0,1,1,5\n", {":2:", "4 cells in this row"}},
        BadInput{"torque_semicolons", Reader::kTorque, "t;tau1;tau2\n0;1;1\n", {":1:", "missing column 't'"}}),
    [](const ::testing::TestParamInfo<BadInput>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace flexarm
