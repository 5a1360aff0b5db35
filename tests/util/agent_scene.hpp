#pragma once
// What the agent tests run smarticles in: a model, its field, an evaluator
// on the whole tree, a blackboard of 10 voxels along the longest axis and an
// empty index of traced lines.

#include "agents/smarticle.hpp"
#include "blackboard/blackboard.hpp"
#include "field/evaluator.hpp"
#include "field/field.hpp"

#include <memory>

namespace smarticles::test {

struct AgentScene {
    field::Model model;
    std::unique_ptr<field::Field> field;
    std::unique_ptr<field::Evaluator> ev;
    std::unique_ptr<blackboard::Blackboard> board;
    agents::TracedIndex traced{1.0};
    explicit AgentScene(field::Model m) : model(std::move(m)) {
        field = std::make_unique<field::Field>(model);
        ev = std::make_unique<field::Evaluator>(*field, field::Restriction::full);
        board = std::make_unique<blackboard::Blackboard>(field->bounds(), blackboard::BlackboardOptions{64, 10});
    }
};

}  // namespace smarticles::test
