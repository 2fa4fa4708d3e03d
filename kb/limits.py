"""Every bound of the knowledge base, in one place (documented in docs/limits.md).

Rule text is bounded before clingo sees it, so that checking and grounding a rule set take a
bounded amount of work; solving is bounded by a time limit. An input beyond a bound is refused
with one ``InputError`` line (exit code 2), never a hang, a crash inside clingo or a traceback.

Plain constants, no imports: ``tabletop plan`` reads ``MAX_HORIZON`` while parsing its options.
"""

from __future__ import annotations

# --- rule files (kb.rules.load_rule_file: --kb FILE, Gymnasium kb=) ---------------------------
MAX_RULE_FILE_BYTES = 1 << 20  # 1 MiB; regular files only (no devices, FIFOs or directories)

# --- rule text (kb.rules.parse_rules: rule files, scenario [rules], kb= text) -----------------
# ASCII only outside comments (clingo's message logger cannot take a non-ASCII character), no
# control characters but tab, newline and carriage return.
MAX_RULES = 1000  # rules in one text (a file, a scenario entry), and in one knowledge base
MAX_RULE_CHARS = 4096  # characters of one rule (its text as written, without comments)
MAX_BODY_LITERALS = 64  # literals in one rule body
MAX_TEXT_LITERALS = 10_000  # body literals of all rules in one text: checking costs about 0.3 ms a literal
MAX_RULE_VARIABLES = 16  # distinct variables in one rule
# Integers written in a rule lie in -MAX_RULE_INTEGER..MAX_RULE_INTEGER. The only numbers of the
# vocabulary are steps, and no plan the planner looks for is longer than MAX_HORIZON; within
# clingo's 32-bit range, so no number wraps around. Arithmetic is + and - only, on at most one
# variable a term, whose integers add up to at most MAX_RULE_INTEGER in absolute value
# (kb.rule_checks._check_arithmetic), so no term's value wraps around either.
MAX_RULE_INTEGER = 1000

# --- grounding (kb.planner) ---------------------------------------------------------------------
# Estimated ground instances of the rules in one plan call: per time step, summed over the rules
# (kb.rules.ground_estimate: each variable ranges over the values of the atom that binds it), times
# the steps of the planner's default horizon, for the scene's blocks. clingo's grounding cannot be
# interrupted, so a rule set above this is refused before any grounding starts. clingo grounds
# about two million instances of a rule that reads the state a second: at most a few seconds.
MAX_GROUND_INSTANCES = 5_000_000

# --- time -----------------------------------------------------------------------------------------
# The default time limit of KnowledgeBase: rule checking (kb.rules.parse_rules), grounding and
# solving of a plan call each end within it (checking: InputError; planning: SolveTimeout).
TIME_LIMIT_S = 10.0

# --- planning ---------------------------------------------------------------------------------------
MAX_HORIZON = 1000  # the longest plan (in steps) KnowledgeBase.plan and `tabletop plan --max-horizon` take
# Up to this many blocks (501 states), a knowledge base whose rules read the state (not the step) and
# give no plan within the default bound is decided by searching every state its puts reach: proven
# unreachable, or planned at the distance found (KnowledgeBase.plan).
SEARCH_BLOCKS = 5
