# Tests of roleswap::behaviours. Each paper rule is a named test (see docs/behaviours.md).
find_package(rapidcheck REQUIRED)

roleswap_add_test(behaviours_schema_tests
  SOURCES schemas_test.cpp schema_properties_test.cpp drive_test.cpp fsm_test.cpp field_test.cpp
  LIBS roleswap::behaviours rapidcheck)
roleswap_add_test(behaviours_coordination_tests
  SOURCES coordination_test.cpp goalie_support_test.cpp world_model_test.cpp localiser_test.cpp
  LIBS roleswap::behaviours)
roleswap_add_test(behaviours_role_tests
  SOURCES roles_test.cpp team_test.cpp
  LIBS roleswap::behaviours)
roleswap_add_test(behaviours_policy_tests
  SOURCES policy_test.cpp hungarian_test.cpp
  LIBS roleswap::behaviours rapidcheck)
roleswap_add_test(behaviours_controller_tests
  SOURCES controller_test.cpp
  LIBS roleswap::behaviours)
roleswap_add_test(behaviours_feature_tests
  SOURCES features_test.cpp
  LIBS roleswap::behaviours)
