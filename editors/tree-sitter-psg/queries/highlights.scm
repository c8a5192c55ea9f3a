; Highlights for psg (Neovim, Helix, Zed).
; Capture names follow nvim-treesitter; Helix and Zed fall back to the
; longest known prefix (e.g. @keyword.conditional -> keyword).
; Neovim lets later patterns win, Helix and Zed earlier ones, so no node is
; captured by two patterns here; plain identifiers are left uncaptured.

; Comments
[
  (line_comment)
  (block_comment)
] @comment

; BEGIN KEYWORDS -- must equal psg::syntax::KEYWORDS (checked by tests/it/editors.rs)
; Declarations
[
  "game"
  "enum"
  "const"
  "input"
  "output"
  "observe"
  "sensor"
  "hint"
  "define"
  "init"
] @keyword

(system_declaration "system" @keyword)
(environment_declaration "environment" @keyword)

; Guards and choices
[
  "allow"
  "when"
  "within"
  "free"
] @keyword

[
  "if"
  "then"
  "else"
] @keyword.conditional

; Safety specification: always not FORMULA
(spec_declaration
  [
    "always"
    "not"
  ] @keyword.directive)

; Goals: eventually FORMULA, always eventually FORMULA, eventually always FORMULA
(reach_declaration
  "eventually" @keyword.directive)
(recurrence_declaration
  ["always" "eventually"] @keyword.directive)
(persistence_declaration
  ["eventually" "always"] @keyword.directive)

; Sensor model values (leaf nodes; the predicates only name their text)
((observe_always) @constant.builtin
  (#eq? @constant.builtin "always"))
((observe_never) @constant.builtin
  (#eq? @constant.builtin "never"))

; Types
[
  "real"
  "int"
  "bool"
] @type.builtin

; Values
[
  "true"
  "false"
] @boolean

((turn) @variable.builtin
  (#eq? @variable.builtin "turn"))

(player
  [
    "system"
    "environment"
  ] @constant.builtin)
; END KEYWORDS

; Declared names
(game_declaration name: (identifier) @module)
(enum_declaration name: (identifier) @type.definition)
(enum_value (identifier) @constant)
(const_declaration name: (identifier) @constant)
(input_declaration name: (identifier) @variable)
(output_declaration name: (identifier) @variable)
(sensor_declaration name: (identifier) @variable)
(define_declaration name: (identifier) @function)

; Types and qualified enum values
(type_identifier (identifier) @type)
(qualified_value value: (identifier) @constant)

; Primed (next-state) variables: x'
(primed operand: (identifier) @variable.parameter)
(primed "'" @operator)

(number) @number

; Operators
[
  "<=>"
  "=>"
  "||"
  "&&"
  "!"
  "=="
  "!="
  "<"
  "<="
  ">"
  ">="
  "+"
  "-"
  "*"
  "/"
  "%"
  "="
  ".."
] @operator

; Punctuation
[
  "("
  ")"
  "{"
  "}"
  "["
  "]"
] @punctuation.bracket

[
  ":"
  ","
  "."
] @punctuation.delimiter

; Built-in functions: abs(t), min(a, b), max(a, b)
(call_expression function: (identifier) @function.builtin)
