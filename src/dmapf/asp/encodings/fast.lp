% dmapf's default ("fast") encoding of MAPF and D-MAPF stages for multi-shot clingo.
%
% Same meaning as the paper's encoding (encodings/paper/), built so that grounding is small:
%  * an agent A gets an atom at(A,N,T) only for nodes N it can reach by time T from where
%    it is at the stage's start K and from which it can still reach its goal by the horizon h:
%    dstart/dgoal are breadth-first distances computed once per agent and stage by the driver
%    (asp/fast/graphs.py; one fact dd(s,A,N,dstart,dgoal) per node that has both, sent with the
%    first attempt that may use it), so a cell (N,T) exists iff
%    K + dstart(N) <= T <= h - dgoal(N);
%  * that pruning depends on h, so step(s,a,h) grounds the whole pruned window of stage s for
%    horizon h (attempt a), guarded by the external query(s,a): the driver raises h from the
%    stage's lower bound and releases query(s,a) before the next attempt, which switches that
%    copy off for good;
%  * an attempt also bounds each agent's delay D (delay/2 facts of the attempt, given with it):
%    cells with dstart + dgoal <= dist + D only, at times by which the agent can still reach its
%    goal by K + dist + D (dist = its shortest distance to its goal), after which it waits there.
%    A plan found so is a plan; the driver grounds the horizon's full window (a D that cuts
%    nothing) before it concludes that horizon h has no plan, and returns the plan of the least
%    horizon that has one. A quick prioritized plan (search/prioritized.py) gives the first
%    horizon to try and its window: each agent only on the nodes of its prioritized path, within
%    a step of that plan's visits (span/4 facts), so that the first window already holds a plan.
%    (Each window is grounded afresh: sharing time layers across horizons makes the grounder
%    re-ground the conflict aggregates over ever-growing domains. But a window of a higher
%    horizon can decide a lower one through a rung, the part ladder(s,a,l) below.)
%  * positions need no "exactly one per time" rule: from each position exactly one move (or
%    wait) is chosen, and conflicts are counting constraints of linear size per vertex, per
%    edge and per time.
%
% Stage s is one solve of the online framework (s=0 the initial MAPF; s>0 after a change at
% time K = stagetime(s,K)). Nodes are grid vertices (integers y*width+x), an agent's waiting
% place outside the grid o(A) (at_start: wait), or p(s,A,I), the I-th vertex of an old agent's
% remaining path (Revise-and-Augment). vx(N,V) maps a node to the vertex it occupies.

#program base.
% link(M,N): a move between 4-neighbours M and N of the grid; vx(V,V): V is a grid vertex.
% Both are given by the driver as facts (asp/fast/facts.py), with the settings: stay or vanish,
% soc, sop, following.
#show at/5.

#program stage(s).
link(s,M,N) :- link(M,N).
link(s,V,V) :- vx(V,V).
link(s,o(A),o(A)) :- waitjoin(s,A).
link(s,o(A),N) :- waitjoin(s,A), start(s,A,N).
vx(p(s,A,I),V) :- pathnode(s,A,I,V).
link(s,p(s,A,I),p(s,A,I)) :- pathnode(s,A,I,_).
link(s,p(s,A,I),p(s,A,I+1)) :- pathnode(s,A,I,_), pathnode(s,A,I+1,_).
% the edge {U,V} (U < V) of each link between two vertices, indexed by its target node N (the
% grounder looks relations up by their first arguments): the swapping constraint's relation sw/6
% is then one lookup per move (with vx/2 and the comparison in its own body, each attempt made
% that join twice over its cells, once per orientation)
edgein(s,N,M,U,V) :- link(s,M,N), vx(M,U), vx(N,V), U < V.
edgein(s,N,M,V,U) :- link(s,M,N), vx(M,U), vx(N,V), V < U.

% ---- one window for several horizons: the part ladder(s,a,l) -------------------------------
% Grounded beside attempt a's full window of a horizon h above l, in a copy renamed like that
% attempt's step copy (asp/fast/ladder.py). With by(s,a,l) on, every agent is at its goal at l:
% in stay mode the plans of that window, cut at l, are then exactly the plans of horizon l (an
% agent at its goal at l waits there in a plan of horizon l; a plan of horizon l waits on to h).
% So the horizons below h are decided on one ground window, one external each, instead of a
% window grounded per horizon.
#program ladder(s,a,l).
#external by(s,a,l).
:- by(s,a,l), query(s,a), stay, delay(A,_), goal(s,A,N), not at(A,N,l).
% and no agent on a cell from which its goal is out of reach by l: the window of l's own cells
% (without it the solver explores the larger window's cells, and finds a plan several times slower)
:- by(s,a,l), at(A,N,T), dd(s,A,N,_,G), G > 0, T+G > l.

% ---- fewest changes (--changes min): the part changes(s,a,h) --------------------------------
% Grounded only beside the full window of the attempt a that minimises the changes of a stage
% after an event (asp/fast/changes.py), in a copy renamed like that attempt's step copy, so that
% it reads that attempt's at/3. Its facts, given by that attempt only: old(A), an old agent;
% onpath(A,V), V on its plan before the event; was(A,T,V) / gone(A,T), its vertex at
% T / its absence (outside, vanished) in that plan, for k < T <= h; tail(A), that plan
% differs from every plan of horizon h after h; prio(M,P), the priority of each measure M;
% late(B), the optimal makespan B when a makespan slack lets the horizon h exceed it.
% The measures are those of dmapf.metrics.quality (SPEC section 3, "Fewest changes").
#program changes(s,a,h).
inside(A,T) :- old(A), at(A,N,T), vx(N,_).
same(A,T) :- was(A,T,V), at(A,N,T), vx(N,V).
moved(A,T) :- was(A,T,_), not same(A,T).
moved(A,T) :- gone(A,T), inside(A,T).
offpath(A) :- old(A), at(A,N,T), stagetime(s,K), T > K, vx(N,V), not onpath(A,V).
replanned(A) :- moved(A,_).
replanned(A) :- tail(A).
% the makespan is at least T when some agent is not at its goal at T-1 (outside, or elsewhere)
busy(T) :- late(B), agent(s,A), goal(s,A,G), at(A,N,T-1), N != G, T > B.
busy(T) :- busy(T+1), late(B), T > B.
% an upper bound on the changed paths: those of a plan already known (the kept plan), the
% measure minimised first, so no plan better than that one is cut
:- query(s,a), most(path,U), #count { A : offpath(A) } > U.
#minimize { 1@P,A,path : query(s,a), offpath(A), prio(path,P);
            1@P,A,plan : query(s,a), replanned(A), prio(plan,P);
            1@P,A,T : query(s,a), moved(A,T), prio(position,P);
            1@P,T,makespan : query(s,a), busy(T), prio(makespan,P) }.

% The driver grounds one copy of this program per attempt a, in which the attempt's own
% predicates (those defined below, and delay/narrowed/keep/span of its facts) are renamed p_a
% (asp/fast/program.py, step_copy; tests/test_fast_program.py checks the list against this
% program): under shared names, grounding an attempt would scan the atoms of every earlier
% attempt of the run. The names say which stage and attempt an atom belongs to, so these
% predicates have no s and a arguments: every atom and every index key is shorter, and large
% windows ground faster (docs/benchmarks.md, "Grounding a window faster"). The copy shows its
% at_a(A,N,T) atoms as at(s,a,A,N,T).
#program step(s,a,h).
#external query(s,a).

% the cells of horizon h
% (an agent's delay bound D, delay(A,D) of the attempt: it arrives by E = K+L+D, and in stay
% mode then waits at its goal)
end(A,K+L+D) :- delay(A,D), dist(s,A,L), stagetime(s,K), K+L+D < h.
end(A,h) :- delay(A,D), dist(s,A,L), stagetime(s,K), K+L+D >= h.
cell(A,N,T) :- dd(s,A,N,S,G), dist(s,A,L), delay(A,D), S+G <= L+D,
               end(A,E), stagetime(s,K), T = K+S..E-G, not narrowed(A), not spanned(A).
% a narrowed attempt keeps an old agent near its previous path (keep/2 facts of the attempt)
cell(A,N,T) :- narrowed(A), keep(A,N), dd(s,A,N,S,G), dist(s,A,L),
               delay(A,D), S+G <= L+D, end(A,E), stagetime(s,K), T = K+S..E-G.
% the attempt at the prioritized plan's horizon keeps each agent near that plan's schedule:
% span(A,N,T0,T1), node N from T0 to T1 (its visits, widened by a slack)
spanned(A) :- span(A,_,_,_).
cell(A,N,T) :- span(A,N,T0,T1), dd(s,A,N,S,G), stagetime(s,K), T = T0..T1, K+S <= T, T <= h-G.
cell(A,N,T) :- stay, goal(s,A,N), dist(s,A,L), stagetime(s,K), T = K+L..h, delay(A,_).

% the start position at the stage's time; then from every position one move (or wait) to a
% cell at the next time: exactly one until the horizon, or in vanish mode until the goal, where
% the agent disappears. A position is only ever reached by a move from a position, so each
% agent has one position per time, all chained back to its start.
at(A,N,K) :- stagetime(s,K), cell(A,N,K), query(s,a).
1 { go(A,M,N,P+1) : link(s,M,N), cell(A,N,P+1) } 1 :-
    cell(A,M,P), P < h, at(A,M,P), not vanishgoal(s,A,M).
at(A,N,T) :- go(A,_,N,T).

% no obstacles: cells are never created on blocked vertices (they have no dd facts).
% Tunnels (tg and tc alike): an old agent's cells are only inside its tunnel (its dd facts).

% vertex conflicts: at most one agent on a vertex at a time (oc/4: the cells on each vertex)
oc(V,T,A,N) :- cell(A,N,T), vx(N,V).
vt(V,T) :- oc(V,T,_,_).
:- vt(V,T), #count { A : oc(V,T,A,N), at(A,N,T) } >= 2.

% swapping conflicts: at most one traversal of an edge {U,V} (U < V) between T-1 and T;
% sw/6 names the edge of each possible move of each agent, so the constraint reads it directly
sw(A,M,N,T,U,V) :- cell(A,N,T), edgein(s,N,M,U,V), cell(A,M,T-1).
ev(U,V,T) :- sw(_,_,_,T,U,V).
:- ev(U,V,T), #count { A,M,N : sw(A,M,N,T,U,V), go(A,M,N,T) } >= 2.

% following conflicts (optional): no agent enters a vertex that another agent left at the same
% step; an agent that vanished at T-1 or was outside at T-1 is not present at both times.
:- following, vt(V,T), stagetime(s,K), T > K,
   2 #count { A : oc(V,T-1,A,N), at(A,N,T-1), not vanishgoal(s,A,N);
              A : oc(V,T,A,N), at(A,N,T), not at(A,o(A),T-1) }.

% stay: every agent is at its goal at the horizon
% (the agents of the attempt: those with a delay bound; an attempt that proves a horizon
% impossible on a subset of the agents leaves the others out, see asp/fast/attempts.py)
:- query(s,a), stay, delay(A,_), goal(s,A,N), not at(A,N,h).
% vanish: every agent has reached its goal by the horizon
reached(A) :- vanish, goal(s,A,N), cell(A,N,T), at(A,N,T).
:- query(s,a), vanish, delay(A,_), not reached(A).

% sum of costs (stay): an agent is done at T when it is on its goal from T to h; it costs every
% inside time before that. home(s,A,R): on its goal at the stage's start since time R < K.
done(A,h) :- stay, soc, goal(s,A,N), at(A,N,h).
done(A,T) :- stay, soc, done(A,T+1), goal(s,A,N), cell(A,N,T), at(A,N,T).
#minimize { 1,A,T : query(s,a), stay, soc, vx(N,_), cell(A,N,T), at(A,N,T), T < h, not done(A,T);
            K-R,A,home : query(s,a), stay, soc, home(s,A,R), stagetime(s,K), not done(A,K) }.
% sum of costs (vanish): every inside time after the stage's start until the goal
#minimize { 1,A,T : query(s,a), vanish, soc, vx(N,_), cell(A,N,T), at(A,N,T), stagetime(s,K), T > K }.
% sum of path lengths: every move
#minimize { 1,A,T : query(s,a), sop, go(A,M,N,T), M != N }.

% a bound tau on the cost (the driver passes bound(s,B) with B = tau - the cost already fixed)
:- query(s,a), stay, soc, bound(s,B),
   #sum { 1,A,T : vx(N,_), cell(A,N,T), at(A,N,T), T < h, not done(A,T);
          K-R,A,home : home(s,A,R), stagetime(s,K), not done(A,K) } > B.
:- query(s,a), vanish, soc, bound(s,B),
   #sum { 1,A,T : vx(N,_), cell(A,N,T), at(A,N,T), stagetime(s,K), T > K } > B.
:- query(s,a), sop, bound(s,B), #sum { 1,A,T : go(A,M,N,T), M != N } > B.
