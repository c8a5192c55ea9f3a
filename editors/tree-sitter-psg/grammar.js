/**
 * @file Tree-sitter grammar for psg models (`.psg` files).
 * @license MIT OR Apache-2.0
 *
 * The language is specified in docs/language.md. This grammar is for editors
 * (highlighting, folding, text objects); it is deliberately a little more
 * lenient than the psg parser (e.g. it does not reject type errors), but it
 * accepts every valid model without ERROR nodes.
 */

/// <reference types="tree-sitter-cli/dsl" />
// @ts-check

// BEGIN KEYWORDS -- must equal psg::syntax::KEYWORDS (checked by tests/it/editors.rs)
const KEYWORDS = [
  'game', 'enum', 'const', 'input', 'output', 'observe', 'sensor', 'hint', 'define',
  'init', 'system', 'environment', 'allow', 'when', 'always', 'eventually', 'never', 'not',
  'turn', 'true', 'false', 'real', 'int', 'bool', 'if', 'then', 'else', 'within',
  'free',
];
// END KEYWORDS

/**
 * A keyword token; fails at generation time if the word is not in KEYWORDS,
 * so the grammar cannot use a keyword that the list above does not declare.
 * @param {string} word
 */
function kw(word) {
  if (!KEYWORDS.includes(word)) {
    throw new Error(`'${word}' is not in KEYWORDS`);
  }
  return word;
}

// Precedence, loosest first (docs/language.md "Formulas and terms").
const PREC = {
  ite: 1,
  equiv: 2,
  implies: 3,
  or: 4,
  and: 5,
  not: 6,
  compare: 7,
  add: 8,
  mul: 9,
  neg: 10,
  prime: 11,
  qualified: 12,
  call: 13,
};

/**
 * One or more `rule`s separated by commas, with an optional trailing comma.
 * @param {RuleOrLiteral} rule
 */
function commaSep1(rule) {
  return seq(rule, repeat(seq(',', rule)), optional(','));
}

module.exports = grammar({
  name: 'psg',

  word: $ => $.identifier,

  extras: $ => [/\s/, $.line_comment, $.block_comment],

  supertypes: $ => [$._declaration, $._expression, $._type],

  rules: {
    source_file: $ => repeat($._declaration),

    _declaration: $ => choice(
      $.game_declaration,
      $.enum_declaration,
      $.const_declaration,
      $.input_declaration,
      $.output_declaration,
      $.observe_declaration,
      $.sensor_declaration,
      $.hint_declaration,
      $.define_declaration,
      $.init_declaration,
      $.system_declaration,
      $.environment_declaration,
      $.spec_declaration,
      $.reach_declaration,
      $.recurrence_declaration,
      $.persistence_declaration,
    ),

    // game NAME
    game_declaration: $ => seq(kw('game'), field('name', $.identifier)),

    // enum NAME { v1, v2, ... }
    enum_declaration: $ => seq(
      kw('enum'),
      field('name', $.identifier),
      '{',
      commaSep1(field('value', $.enum_value)),
      '}',
    ),
    enum_value: $ => $.identifier,

    // const NAME = EXPR
    const_declaration: $ => seq(
      kw('const'),
      field('name', $.identifier),
      '=',
      field('value', $._expression),
    ),

    // input NAME: TYPE
    input_declaration: $ => seq(
      kw('input'),
      field('name', $.identifier),
      ':',
      field('type', $._type),
    ),

    // output NAME: ENUM
    output_declaration: $ => seq(
      kw('output'),
      field('name', $.identifier),
      ':',
      field('type', $._type),
    ),

    _type: $ => choice($.primitive_type, $.range_type, $.type_identifier),
    primitive_type: _ => choice(kw('real'), kw('int'), kw('bool')),
    // int[LO..HI], real[LO..HI]
    range_type: $ => seq(
      choice(kw('int'), kw('real')),
      '[',
      field('low', $._expression),
      '..',
      field('high', $._expression),
      ']',
    ),
    type_identifier: $ => $.identifier,

    // observe NAME, ... always | never | when FORMULA
    observe_declaration: $ => seq(
      kw('observe'),
      field('name', $.identifier),
      repeat(seq(',', field('name', $.identifier))),
      field('visibility', choice(
        $.observe_always,
        $.observe_never,
        $.observe_when,
        $.observe_within,
      )),
    ),
    observe_always: _ => kw('always'),
    observe_never: _ => kw('never'),
    observe_when: $ => seq(kw('when'), field('condition', $._expression)),
    observe_within: $ => seq(kw('within'), field('bound', $._expression)),

    // sensor NAME: FORMULA [when FORMULA]
    sensor_declaration: $ => seq(
      kw('sensor'),
      field('name', $.identifier),
      ':',
      field('predicate', $._expression),
      optional(seq(kw('when'), field('condition', $._expression))),
    ),

    // hint FORMULA
    hint_declaration: $ => seq(kw('hint'), field('formula', $._expression)),

    // define NAME = FORMULA
    define_declaration: $ => seq(
      kw('define'),
      field('name', $.identifier),
      '=',
      field('body', $._expression),
    ),

    // init FORMULA
    init_declaration: $ => seq(kw('init'), field('condition', $._expression)),

    // system { allow FORMULA when GUARD ... when COND: UPDATE ... }
    system_declaration: $ => seq(
      kw('system'),
      '{',
      repeat(choice($.allow_clause, $.system_update)),
      '}',
    ),
    // An update of the system's move (docs/semantics.md, "System updates").
    system_update: $ => seq(
      kw('when'),
      field('condition', $._expression),
      ':',
      field('body', $._expression),
    ),
    allow_clause: $ => seq(
      kw('allow'),
      field('value', $._expression),
      kw('when'),
      field('guard', $._expression),
    ),

    // environment { when GUARD: FORMULA ... }  or  environment FORMULA
    environment_declaration: $ => seq(
      kw('environment'),
      choice(
        field('body', $.environment_block),
        field('relation', $._expression),
      ),
    ),
    environment_block: $ => seq('{', repeat($.environment_branch), '}'),
    environment_branch: $ => seq(
      kw('when'),
      field('guard', $._expression),
      ':',
      field('body', $._expression),
    ),

    // always not FORMULA
    spec_declaration: $ => seq(
      kw('always'),
      kw('not'),
      field('unsafe', $._expression),
    ),

    // eventually FORMULA
    reach_declaration: $ => seq(
      kw('eventually'),
      field('goal', $._expression),
    ),

    // always eventually FORMULA
    recurrence_declaration: $ => seq(
      kw('always'),
      kw('eventually'),
      field('goal', $._expression),
    ),

    // eventually always FORMULA
    persistence_declaration: $ => seq(
      kw('eventually'),
      kw('always'),
      field('goal', $._expression),
    ),

    // ---------------------------------------------------------------- formulas

    _expression: $ => choice(
      $.identifier,
      $.qualified_value,
      $.primed,
      $.number,
      $.boolean,
      $.turn,
      $.player,
      $.parenthesized_expression,
      $.unary_expression,
      $.binary_expression,
      $.if_expression,
      $.call_expression,
      $.free_expression,
    ),

    // free x: a conjunct of an environment branch (the checker says where it may stand)
    free_expression: $ => seq(kw('free'), field('input', $.identifier)),

    // abs(x - y), min(a, b), max(a, b, c): the checker knows the functions
    call_expression: $ => prec(PREC.call, seq(
      field('function', $.identifier),
      '(',
      optional(commaSep1(field('argument', $._expression))),
      ')',
    )),

    // Move.right
    qualified_value: $ => prec(PREC.qualified, seq(
      field('type', $.type_identifier),
      '.',
      field('value', $.identifier),
    )),

    // x'  (and NAME' for a define)
    primed: $ => prec(PREC.prime, seq(field('operand', $.identifier), "'")),

    number: _ => token(/\d+(\.\d+)?/),

    boolean: _ => choice(kw('true'), kw('false')),

    turn: _ => kw('turn'),

    // the values of `turn`
    player: _ => choice(kw('system'), kw('environment')),

    parenthesized_expression: $ => seq('(', $._expression, ')'),

    unary_expression: $ => choice(
      prec(PREC.not, seq(field('operator', '!'), field('operand', $._expression))),
      prec(PREC.neg, seq(field('operator', '-'), field('operand', $._expression))),
    ),

    binary_expression: $ => {
      /** @type {[string, number, 'left' | 'right'][]} */
      const table = [
        ['<=>', PREC.equiv, 'left'],
        ['=>', PREC.implies, 'right'],
        ['||', PREC.or, 'left'],
        ['&&', PREC.and, 'left'],
        ['==', PREC.compare, 'left'],
        ['!=', PREC.compare, 'left'],
        ['<', PREC.compare, 'left'],
        ['<=', PREC.compare, 'left'],
        ['>', PREC.compare, 'left'],
        ['>=', PREC.compare, 'left'],
        ['+', PREC.add, 'left'],
        ['-', PREC.add, 'left'],
        ['*', PREC.mul, 'left'],
        ['/', PREC.mul, 'left'],
        ['%', PREC.mul, 'left'],
      ];
      return choice(...table.map(([op, p, assoc]) => {
        const rule = seq(
          field('left', $._expression),
          field('operator', op),
          field('right', $._expression),
        );
        return assoc === 'right' ? prec.right(p, rule) : prec.left(p, rule);
      }));
    },

    // if C then A else B  -- extends as far right as possible
    if_expression: $ => prec.right(PREC.ite, seq(
      kw('if'),
      field('condition', $._expression),
      kw('then'),
      field('consequence', $._expression),
      kw('else'),
      field('alternative', $._expression),
    )),

    identifier: _ => /[A-Za-z_][A-Za-z0-9_]*/,

    line_comment: _ => token(seq('//', /[^\n]*/)),

    // block comments do not nest
    block_comment: _ => token(seq('/*', /[^*]*\*+([^/*][^*]*\*+)*/, '/')),
  },
});
