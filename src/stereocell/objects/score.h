// Scores found objects (objects.json) against the truth of a rendered
// stage (truth.json from `stereocell synth stage`): one-to-one by
// top-centre distance within a gate (in the truth's table frame: our
// rectified-frame top centres through rect_left_from_left and the truth's
// table_from_left when both are there), then recall, precision, class
// accuracy, height and centre errors, and a row per true object.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace stereocell::objects {

// The names are for error messages. Throws InvalidInput when either file
// lacks what it needs.
nlohmann::json ScoreObjects(const nlohmann::json& truth,
                            const nlohmann::json& found,
                            double gate_mm,
                            const std::string& truth_name,
                            const std::string& objects_name);

}  // namespace stereocell::objects
