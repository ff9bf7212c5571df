# The λ-calculus translator's lexicon: English words and phrases -> (CCG category, typed λ-term, weight).
#
# Types: e (entities), t (formulas), c = t -> t (tasks: given what must follow, the formula that does the
# task and then that). A sentence is an S; its formula is its term applied to `true`.
# Categories: S (task), P (condition; P[a] achievement, P[s] state, P[e] event not asked for by itself), NP, N, NT ("next to Y"), UP (particle).
# `words` lists alternative phrasings separated by "|". `weight` (default 1) multiplies a reading's score;
# `kind` tags what a functor builds (seq, conj, anchored, clause), `penalize_args` multiplies the score when an
# argument of that kind is consumed, `anaphora_bonus` when an argument contains a pronoun.

constants:
  "true": t
  "false": t
  not: t -> t
  and: t -> t -> t
  or: t -> t -> t
  implies: t -> t -> t
  F: t -> t
  G: t -> t
  X: t -> t
  U: t -> t -> t
  # predicates, grounded through the vocabulary (BabyAI atom templates)
  at: e -> t
  carrying: e -> t
  picked_up: e -> t
  opened: e -> t
  open: e -> t
  next_to: e -> e -> t
  put_next_to: e -> e -> t
  drop: e -> t
  # object nouns, their modifiers, pronouns
  ball: e
  box: e
  key: e
  door: e
  object: e
  red: e -> e
  green: e -> e
  blue: e -> e
  purple: e -> e
  yellow: e -> e
  grey: e -> e
  left: e -> e
  right: e -> e
  front: e -> e
  behind: e -> e
  plural: e -> e
  it: e
  that: e
  them: e
  particle: e

# how entity constants are read as object descriptions
nouns: [ball, box, key, door, object]
modifiers:
  color: [red, green, blue, purple, yellow, grey]
  loc: [left, right, front, behind]
  plural: [plural]
pronouns: {it: singular, that: singular, them: plural}

# what a pronoun's referent must be for each predicate argument (used to pick the last *compatible* referent)
selection:
  at: [any]
  carrying: [portable]
  picked_up: [portable]
  opened: [openable]
  open: [openable]
  next_to: [portable, any]
  put_next_to: [portable, any]
  drop: [held]
classes:
  portable: [ball, box, key, object]
  openable: [door, box, object]
  held: {argument_of: [picked_up, carrying]}  # what was picked up or held before

# predicates defined by other terms, expanded after pronouns are resolved
definitions:
  drop: \x:e. not(carrying(x))

# How a predicate names a proposition of a plain vocabulary ({0}, {1}: the words of its arguments), tried in
# order; an object vocabulary grounds through its own atom templates instead.
plain_names:
  at: ["at {0}", "{0}", "reach {0}", "visit {0}", "near {0}"]
  carrying: ["carrying {0}", "holding {0}", "have {0}"]
  picked_up: ["picked up {0}", "pick up {0}", "carrying {0}", "holding {0}"]
  opened: ["opened {0}", "open {0}", "{0} open", "{0} opened"]
  open: ["open {0}", "{0} open", "opened {0}", "{0} is open"]
  next_to: ["{0} next to {1}"]
  put_next_to: ["put {0} next to {1}", "{0} next to {1}"]

ignore: [please, now]

unary:
  - name: imperative
    from: "P[a]"
    to: S
    sem: \p:t. \k:t. F(and(p, k))
    kind: clause
  - name: bare plural
    from: N
    to: NP
    sem: \x:e. x
    weight: 0.5

entries:
  # --- determiners, nouns, colours, locations, pronouns -------------------------------------------------
  - {words: "a | an | the | any | some", cat: NP/N, sem: '\x:e. x'}
  - {words: "ball", cat: N, sem: 'ball'}
  - {words: "box", cat: N, sem: 'box'}
  - {words: "key", cat: N, sem: 'key'}
  - {words: "door", cat: N, sem: 'door'}
  - {words: "object | thing", cat: N, sem: 'object'}
  - {words: "balls", cat: N, sem: 'plural(ball)'}
  - {words: "boxes", cat: N, sem: 'plural(box)'}
  - {words: "keys", cat: N, sem: 'plural(key)'}
  - {words: "doors", cat: N, sem: 'plural(door)'}
  - {words: "objects | things", cat: N, sem: 'plural(object)'}
  - {words: "red", cat: N/N, sem: '\x:e. red(x)'}
  - {words: "green", cat: N/N, sem: '\x:e. green(x)'}
  - {words: "blue", cat: N/N, sem: '\x:e. blue(x)'}
  - {words: "purple", cat: N/N, sem: '\x:e. purple(x)'}
  - {words: "yellow", cat: N/N, sem: '\x:e. yellow(x)'}
  - {words: "grey | gray", cat: N/N, sem: '\x:e. grey(x)'}
  - {words: "on your left | to your left | on the left", cat: N\N, sem: '\x:e. left(x)'}
  - {words: "on your right | to your right | on the right", cat: N\N, sem: '\x:e. right(x)'}
  - {words: "in front of you | ahead of you | ahead", cat: N\N, sem: '\x:e. front(x)'}
  - {words: "behind you", cat: N\N, sem: '\x:e. behind(x)'}
  - {words: "it | this", cat: NP, sem: 'it', pronoun: true}
  - {words: "that", cat: NP, sem: 'that', pronoun: true}
  - {words: "them | those", cat: NP, sem: 'them', pronoun: true}

  # --- verbs: conditions on one moment ---------------------------------------------------------------------
  - words: "go to | reach | get to | visit | go next to | walk to | move to | navigate to | head to | approach | find"
    cat: "P[a]/NP"
    sem: \x:e. at(x)
  - words: "pick up | grab | take | collect | fetch | get"
    cat: "P[a]/NP"
    sem: \x:e. picked_up(x)
  - {words: "pick", cat: "(P[a]/UP)/NP", sem: '\x:e. \u:e. picked_up(x)'}
  - {words: "up", cat: UP, sem: 'particle'}
  - words: "open | unlock | toggle"
    cat: "P[a]/NP"
    sem: \x:e. opened(x)
  # A put completes at a drop, which the verifier only counts when it saw the object carried at the step
  # before -- never at the first step it checks -- so the task is "X F put" (rbp_babyai.semantics); as a
  # condition ("until you put ...") it is the event itself, P[e]: not raised to a task by the imperative.
  - words: "put | place | move | drop | bring | set"
    cat: "(S/NT)/NP"
    sem: \x:e. \y:e. \k:t. X(F(and(put_next_to(x, y), k)))
    kind: clause
  - words: "put | place | move | drop | bring | set"
    cat: "(P[e]/NT)/NP"
    sem: \x:e. \y:e. put_next_to(x, y)
  - {words: "next to | beside | near | close to | adjacent to", cat: NT/NP, sem: '\y:e. y'}
  - words: "drop | put down | release | let go of | leave"
    cat: "P[a]/NP"
    sem: \x:e. drop(x)
  - words: "keep | hold | carry | keep holding | keep carrying | hold on to | hold onto"
    cat: "P[s]/NP"
    sem: \x:e. carrying(x)
  - {words: "are at | are next to | are in front of | stand at", cat: "P[s]/NP", sem: '\x:e. at(x)'}
  - {words: "are carrying | are holding | have | are still carrying", cat: "P[s]/NP", sem: '\x:e. carrying(x)'}
  - {words: "have picked up | picked up", cat: "P[a]/NP", sem: '\x:e. picked_up(x)'}
  - {words: "have opened | opened", cat: "P[a]/NP", sem: '\x:e. opened(x)'}
  - {words: "see | are near", cat: "P[s]/NP", sem: '\x:e. at(x)', weight: 0.5}
  - {words: "is open", cat: "P[s]\\NP", sem: '\x:e. open(x)'}
  - {words: "you | you have", cat: "P[a]/P[a]", sem: '\p:t. p'}
  - {words: "you", cat: "P[s]/P[s]", sem: '\p:t. p'}
  - {words: "you", cat: "P[e]/P[e]", sem: '\p:t. p'}
  - words: "avoid | stay away from | keep away from | never go to | do not go to | don't go to | do n't go to"
    cat: S/NP
    sem: \x:e. \k:t. and(G(not(at(x))), k)
    kind: clause
  - words: "avoid | stay away from | keep away from"
    cat: "P[s]/NP"
    sem: \x:e. not(at(x))
    weight: 0.5

  # --- temporal adverbs and operators --------------------------------------------------------------------
  - {words: "eventually | finally | at some point | later", cat: S/P, sem: '\p:t. \k:t. F(and(p, k))', kind: clause}
  - {words: "immediately | right away | at once | directly", cat: S/P, sem: '\p:t. \k:t. X(and(p, k))', kind: anchored}
  - {words: "always | at all times | keep", cat: S/P, sem: '\p:t. \k:t. and(G(p), k)', kind: clause}
  - words: "never | do not | don't | do n't | you must not | you should not | must not"
    cat: S/P
    sem: \p:t. \k:t. and(G(not(p)), k)
    kind: clause
  - {words: "do not | don't | do n't | not", cat: "P[s]/P", sem: '\p:t. not(p)', weight: 0.5}
  - {words: "until | till", cat: (S\P)/P, sem: '\c:t. \s:t. \k:t. U(s, and(c, k))', kind: clause}
  - words: "when | whenever | every time | each time | if | once"
    cat: (S/S)/P
    sem: \p:t. \A:c. \k:t. and(G(implies(p, A(true))), k)
    kind: clause
  - words: "when | whenever | every time | each time | if"
    cat: (S\S)/P
    sem: \p:t. \A:c. \k:t. and(G(implies(p, A(true))), k)
    kind: clause
  - {words: ",", cat: (S/S)\(S/S), sem: '\f:c -> c. f'}
  - {words: "first | first of all", cat: S/S, sem: '\A:c. A'}
  - {words: "either", cat: S/S, sem: '\A:c. A', weight: 0.9}

  # --- sequencing and coordination -----------------------------------------------------------------------
  - words: "then | , then | and then | , and then | after that | , after that | and after that | afterwards | , afterwards | next | , next | before | , before"
    cat: (S\S)/S
    sem: \B:c. \A:c. \k:t. A(B(k))
    kind: seq
  - words: "after you | , after you | after | once you have | after you have"
    cat: (S\S)/S
    sem: \B:c. \A:c. \k:t. B(A(k))
    kind: seq
  - words: "before you"
    cat: (S\S)/S
    sem: \B:c. \A:c. \k:t. A(B(k))
    kind: seq
  # "A and B": both, in any order (the Baby Language's meaning) ...
  - words: "and | , and | as well as"
    cat: (S\S)/S
    sem: \B:c. \A:c. \k:t. and(A(k), B(k))
    kind: conj
    weight: 0.6
    penalize_args: {seq: 0.05, anchored: 0.1}
  # ... or A, then B (narrative order; likelier when B refers back to A's object)
  - words: "and | , and"
    cat: (S\S)/S
    sem: \B:c. \A:c. \k:t. A(B(k))
    kind: seq
    weight: 0.4
    anaphora_bonus: 4.0
    penalize_args: {seq: 0.05}
  - words: "or | , or"
    cat: (S\S)/S
    sem: \B:c. \A:c. \k:t. or(A(k), B(k))
    kind: conj
    penalize_args: {seq: 0.05}
  - {words: "and | while", cat: (P\P)/P, sem: '\q:t. \p:t. and(p, q)', weight: 0.2}
  - {words: "or", cat: (P\P)/P, sem: '\q:t. \p:t. or(p, q)', weight: 0.2}
