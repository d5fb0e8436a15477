# The malformed inputs and what the one-line error for each must contain. `key` is the key path
# (null where the file cannot be parsed that far), `line` the line where the parser knows it
# (null where it does not), `says` a fragment of the message. `file` names another file when the
# mistake is in a file the scenario refers to (relative to the scenario).
#
# models/ files are read by check, compile and show; scenarios/ by run; mazes/ by run through a
# scenario that refers to them. tests/test_bad_inputs.py checks every entry, and that every .yaml
# in these folders is listed here (valid/ holds the well-formed files the scenarios refer to).

models:
  acos_out_of_range.yaml: {line: 3, key: "plant.x", says: "'acos(2)' is not a finite real number (a"}
  attribute.yaml: {line: 3, key: "plant.x", says: "attribute access is not allowed in an"}
  boolean_as_number.yaml: {line: 3, key: "parameters.gain", says: "expected a number, got a boolean"}
  parameter_sign_unknown.yaml: {line: 3, key: "parameters.gain.sign", says: "expected one of positive, negative, got 'upward'"}
  parameter_sign_default.yaml: {line: 4, key: "parameters.gain.default", says: "expected a positive number (sign: positive), got 0"}
  brackets_too_deep.yaml: {line: 3, key: "plant.x", says: "brackets are nested deeper than 40"}
  c_keyword.yaml: {line: 1, key: "name", says: "model name 'int' is reserved (a C or"}
  c_keyword_mode.yaml: {line: 4, key: "modes[0].name", says: "mode name 'while' is reserved (a C or"}
  chained_inequality.yaml: {line: 5, key: "modes[0].invariants[0]", says: "expected one inequality such as 'u <= 3'"}
  clock_number.yaml: {line: 6, key: "clock", says: "expected a mapping, got a number"}
  clock_too_long.yaml: {line: 6, key: "clock.t_max", says: "expected at most 1e+06 s (the longest"}
  comparison_in_plant.yaml: {line: 3, key: "plant.x", says: "a comparison is not allowed in an"}
  control_character.yaml: {line: 1, key: null, says: "not valid YAML: unacceptable character"}
  cost_list.yaml: {line: 5, key: "cost", says: "expected a number or an expression, got a"}
  deep_brackets.yaml: {line: 3, key: "plant.x", says: "expression is longer than 4000 characters"}
  deep_yaml.yaml: {line: 2, key: null, says: "not valid YAML: exceeded maximum nesting"}
  division_by_zero.yaml: {line: 3, key: "plant.x", says: "division by zero"}
  dunder_builtins.yaml: {line: 3, key: "plant.x", says: "unknown name '__builtins__' (known: x)"}
  duplicate_key.yaml: {line: 6, key: "cost", says: "duplicate key"}
  duplicate_mode.yaml: {line: 6, key: "modes[1]", says: "mode 'a' is declared twice"}
  e999_length.yaml: {line: 5, key: "body.length", says: "expected a finite number, got '1e999'"}
  empty.yaml: {line: null, key: null, says: "file is empty; expected a mapping"}
  from_goal_unknown_state.yaml: {line: 3, key: "parameters.target.from_goal", says: "'z' is not a declared state (states: x)"}
  family_without_placeholder.yaml: {line: 6, key: "modes[0].family", says: "the name template 'drive' has no"}
  forced_number.yaml: {line: 5, key: "modes[0].invariants[0].forced", says: "expected a string, got a number"}
  fstring.yaml: {line: 3, key: "plant.x", says: "an f-string is not allowed in an"}
  guard_number.yaml: {line: 6, key: "transitions[0].guard", says: "expected an inequality such as 'u <= 3'"}
  huge_integer.yaml: {line: 3, key: "plant.x", says: "integer literal too large"}
  huge_power.yaml: {line: 3, key: "plant.x", says: "exponent 387420489 is larger than 64"}
  import_call.yaml: {line: 3, key: "plant.x", says: "attribute access ('.system') is not"}
  inf_clock.yaml: {line: 6, key: "clock.t_max", says: "expected a finite number, got '.inf'"}
  inf_in_expression.yaml: {line: 3, key: "plant.x", says: "numbers must be finite"}
  invalid_identifier.yaml: {line: 2, key: "states.x-y", says: "state 'x-y' is not a valid identifier (a"}
  invariant_without_state.yaml: {line: 5, key: "modes[0].invariants[0]", says: "an invariant must depend on the state"}
  lambda.yaml: {line: 3, key: "plant.x", says: "a lambda is not allowed in an expression"}
  log_zero.yaml: {line: 3, key: "plant.x", says: "'zoo' is not a finite real number (a"}
  merge_key.yaml: {line: 3, key: "states", says: "YAML merge keys ('<<') are not supported"}
  missing_body_width.yaml: {line: 5, key: "body", says: "missing required key 'width'"}
  missing_cost.yaml: {line: 1, key: "(top level)", says: "missing required key 'cost'"}
  missing_derivative.yaml: {line: 3, key: "plant", says: "missing the derivative of state 'y'"}
  missing_input_value.yaml: {line: 6, key: "modes[0]", says: "mode 'forward' gives no value for input"}
  missing_parameter_default.yaml: {line: 4, key: "parameters.gain", says: "missing required key 'default'"}
  model_name_prefix.yaml: {line: 2, key: "states.BAD_OK", says: "'BAD_OK' starts with the model name: the"}
  modes_mapping.yaml: {line: 4, key: "modes", says: "expected a non-empty list of modes and"}
  name_number.yaml: {line: 1, key: "name", says: "model name 42 is not a valid identifier"}
  nan_cost.yaml: {line: 5, key: "cost", says: "expected a finite number, got '.nan'"}
  nan_parameter.yaml: {line: 4, key: "parameters.gain.default", says: "expected a finite number, got '.NaN'"}
  negative_length.yaml: {line: 5, key: "body.length", says: "expected a positive number, got -0.7"}
  negative_max_step.yaml: {line: 6, key: "numeric.max_step", says: "expected a positive number, got -0.001"}
  nested_power.yaml: {line: 3, key: "plant.x", says: "exponent 4096 is larger than 64"}
  newline_in_key.yaml: {line: 3, key: "states.x\\ny", says: "state 'x\\ny' is not a valid identifier (a"}
  no_collision_without_body.yaml: {line: 4, key: "invariants[0]", says: "'no_collision' needs a 'body' section"}
  not_proper.yaml: {line: 16, key: "modes[2].invariants[1]", says: "not proper: in mode 'TWR' '2*phi <= pi/2'"}
  not_utf8.yaml: {line: null, key: null, says: "file is not valid UTF-8 (byte 0)"}
  octal_number.yaml: {line: 6, key: "clock.t_max", says: "ambiguous number '010': YAML 1.1 reads a"}
  overflow_expression.yaml: {line: 3, key: "plant.x", says: "the number 1.00e+309 is not a finite"}
  parameter_default_text.yaml: {line: 4, key: "parameters.gain.default", says: "expected a number, got a string"}
  plant_string.yaml: {line: 3, key: "plant", says: "expected a mapping, got a string"}
  pose_nested_list.yaml: {line: 5, key: "body.pose[0]", says: "['x'] is not a declared state"}
  pose_repeats_state.yaml: {line: 5, key: "body.pose[1]", says: "'x' appears twice: the pose needs three"}
  python_keyword_state.yaml: {line: 2, key: "states.lambda", says: "state 'lambda' is reserved (a C or Python"}
  python_tag.yaml: {line: 1, key: "name", says: "unsupported YAML tag"}
  rear_offset_beyond_length.yaml: {line: 5, key: "body.rear_offset", says: "expected at most the length (0.7 m), got"}
  reserved_c_macro.yaml: {line: 2, key: "states.NULL", says: "state 'NULL' is reserved (a C or Python"}
  reserved_hg_prefix.yaml: {line: 3, key: "parameters.hg_gain", says: "parameter 'hg_gain' is reserved (a C or"}
  reserved_t.yaml: {line: 2, key: "states.t", says: "state 't' is reserved (a C or Python"}
  reserved_template_macro.yaml: {line: 3, key: "inputs.T_LIMIT", says: "input 'T_LIMIT' is reserved (a C or"}
  sqrt_negative.yaml: {line: 3, key: "plant.x", says: "'I' is not a finite real number (a"}
  state_also_parameter.yaml: {line: 3, key: "parameters.x", says: "'x' is already declared under states"}
  statement_assign.yaml: {line: 3, key: "plant.x", says: "not a valid expression: 'y = 1'"}
  statement_import.yaml: {line: 3, key: "plant.x", says: "not a valid expression: 'import os'"}
  states_list.yaml: {line: 2, key: "states", says: "expected a mapping, got a list"}
  subscript.yaml: {line: 3, key: "plant.x", says: "subscripting is not allowed in an"}
  syntax_error.yaml: {line: 3, key: "plant.x", says: "not a valid expression: 'x +'"}
  syntax_warning.yaml: {line: 3, key: "plant.x", says: "not a valid expression: '1if x else 2'"}
  terminal_reads_input.yaml: {line: 7, key: "terminal", says: "it may read states and parameters, not the input 'v'"}
  tmin_gt_tmax.yaml: {line: 4, key: "clock.t_min", says: "t_min (0.5 s) must not exceed t_max (0.1"}
  too_long_expression.yaml: {line: 3, key: "plant.x", says: "expression is longer than 4000 characters"}
  too_many_modes.yaml: {line: 5, key: "modes", says: "the model declares 289 modes; at most 256"}
  top_level_list.yaml: {line: 1, key: "(top level)", says: "expected a mapping, got a list"}
  two_documents.yaml: {line: 6, key: null, says: "not valid YAML: but found another document"}
  unit_list.yaml: {line: 3, key: "states.x.unit", says: "expected a string, got a list"}
  unknown_forced_target.yaml: {line: 5, key: "modes[0].invariants[0].forced", says: "forced transition to unknown mode 'halt'"}
  unknown_function.yaml: {line: 3, key: "plant.x", says: "call of 'erf' is not allowed (functions"}
  unknown_input.yaml: {line: 6, key: "modes[0].inputs.w", says: "'w' is not a declared input (inputs: v, u)"}
  unknown_mode.yaml: {line: 5, key: "transitions[0].to", says: "'b' matches no mode (modes: a)"}
  unknown_name.yaml: {line: 3, key: "plant.x", says: "unknown name 'y' (known: x)"}
  unknown_parameter.yaml: {line: 5, key: "cost", says: "unknown name 'goal_x' (known: x)"}
  unknown_pose_state.yaml: {line: 5, key: "body.pose[2]", says: "'psi' is not a declared state"}
  unknown_reset_state.yaml: {line: 6, key: "transitions[0].reset.z", says: "'z' is not a declared state"}
  unknown_safe_mode.yaml: {line: 6, key: "safe_mode", says: "unknown mode 'halt' (modes: a)"}
  unknown_state_in_plant.yaml: {line: 5, key: "plant.z", says: "'z' is not a declared state (states: x)"}
  unknown_top_key.yaml: {line: 6, key: "solver", says: "unknown key 'solver' (allowed: name"}
  yaml_bomb.yaml: {line: 1, key: "f[0][3][3][7][2][1]", says: "document expands to more than 100000"}
  zero_width.yaml: {line: 5, key: "body.width", says: "expected a positive number, got 0"}
scenarios:
  plant_file_missing.yaml: {line: 6, key: "plant.file", says: "no such file: no_such_robot.plant.yaml"}
  plant_inflate_negative.yaml: {line: 6, key: "plant.inflate", says: "expected a number >= 0, got -1"}
  plant_with_noise.yaml: {line: 6, key: "noise", says: "with an engine plant the robot is the plant"}
  plant_track_not_a_flag.yaml: {line: 6, key: "plant.track", says: "expected true or false, got a number"}
  plant_joint_out_of_range.yaml: {line: 6, key: "plant.pose[3]", says: "expected a joint index of husky (0 to 9)"}
  plant_position_without_rate.yaml: {line: 12, key: "plant.motors[1]", says: "a position motor needs 'max_velocity'"}
  plant_safety_below_wall.yaml: {line: 5, key: "safety", says: "safety must cover their half thickness, 0.01 m"}
  plant_unknown_name.yaml: {line: 11, key: "plant.motors[0].velocity", says: "unknown name 'speed'"}
  plant_unknown_robot.yaml: {line: 6, key: "plant.robot", says: "unknown robot 'turtlebot' (robots: racecar, husky)"}
  controller_tmin_gt_tmax.yaml: {line: 5, key: "controller.t_min", says: "t_min (0.5 s) must not exceed t_max (0.2"}
  controller_unknown_key.yaml: {line: 5, key: "controller.dt", says: "unknown key 'dt' (allowed: horizon"}
  deadline_negative.yaml: {line: 5, key: "controller.deadline", says: "expected a positive number, got -0.005"}
  empty.yaml: {line: null, key: null, says: "file is empty; expected a mapping"}
  goal_outside_bounds.yaml: {line: 4, key: "goal.x", says: "goal x = 7 lies outside the maze bounds"}
  horizon_infinite.yaml: {line: 5, key: "controller.horizon", says: "expected a finite number, got '.inf'"}
  maze_is_a_folder.yaml: {line: 2, key: "maze", says: "no such file: ../valid"}
  missing_goal.yaml: {line: 1, key: "(top level)", says: "missing required key 'goal'"}
  missing_start_value.yaml: {line: 3, key: "start", says: "missing a start value for state 'theta'"}
  model_is_malformed.yaml: {line: 5, key: "transitions[0].to", says: "'b' matches no mode (modes: a)", file: "../unknown_mode.yaml"}
  model_missing_file.yaml: {line: 1, key: "model", says: "no such file: ../valid/no_such_car.yaml"}
  model_not_a_path.yaml: {line: 1, key: "model", says: "expected a path relative to the scenario"}
  negative_safety.yaml: {line: 5, key: "safety", says: "expected a number >= 0"}
  noise_seed_fraction.yaml: {line: 5, key: "noise.seed", says: "expected a whole number >= 0"}
  schedule_unknown_key.yaml: {line: 6, key: "schedule[0].params", says: "unknown key 'params' (allowed: t"}
  start_in_wall.yaml: {line: 3, key: "start", says: "the start pose puts the body across a wall"}
  start_not_a_number.yaml: {line: 3, key: "start.theta", says: "expected a finite number"}
  start_outside_bounds.yaml: {line: 3, key: "start.y", says: "start y = 5 lies outside the maze bounds"}
  time_limit_huge.yaml: {line: 5, key: "limits.time", says: "expected at most 1e+06 s, got 1e+300"}
  goal_stated_twice.yaml: {line: 5, key: "parameters.goal_x", says: "4 disagrees with goal.x = 3; model car takes goal_x from goal.x"}
  unknown_goal_state.yaml: {line: 4, key: "goal.z", says: "'z' is not a state of model car"}
  unknown_parameter.yaml: {line: 5, key: "parameters.goal_z", says: "'goal_z' is not a parameter of model car"}
  parameter_against_sign.yaml: {line: 5, key: "parameters.v_max", says: "expected a positive number (the model declares v_max positive), got -0.5"}
  schedule_against_sign.yaml: {line: 6, key: "schedule[0].parameters.v_max", says: "expected a positive number (the model declares v_max positive), got 0"}
  unknown_start_mode.yaml: {line: 3, key: "start.mode", says: "unknown mode 'park'"}
  unknown_top_key.yaml: {line: 5, key: "walls", says: "unknown key 'walls' (allowed: model"}
mazes:
  bounds_inverted.yaml: {line: 1, key: "bounds", says: "expected xmin < xmax and ymin < ymax"}
  bounds_three_numbers.yaml: {line: 1, key: "bounds", says: "expected [xmin, ymin, xmax, ymax] (m)"}
  description_list.yaml: {line: 1, key: "description", says: "expected a string"}
  empty.yaml: {line: null, key: null, says: "file is empty; expected a mapping"}
  no_walls.yaml: {line: 2, key: "walls", says: "a maze needs at least one wall"}
  not_a_mapping.yaml: {line: 1, key: "(top level)", says: "expected a mapping with 'walls'"}
  unknown_key.yaml: {line: 3, key: "start", says: "unknown key 'start' (allowed: walls"}
  wall_far_away.yaml: {line: 2, key: "walls[0]", says: "wall coordinates must be finite, at most"}
  wall_infinite.yaml: {line: 2, key: "walls[0][2]", says: "expected a finite number, got '.inf'"}
  wall_not_numbers.yaml: {line: 2, key: "walls[0]", says: "expected a wall [x1, y1, x2, y2] of four"}
  wall_three_numbers.yaml: {line: 2, key: "walls[0]", says: "expected a wall [x1, y1, x2, y2] of four"}
  walls_missing.yaml: {line: 1, key: "(top level)", says: "missing required key 'walls'"}
  zero_length_wall.yaml: {line: 3, key: "walls[1]", says: "wall has zero length"}
