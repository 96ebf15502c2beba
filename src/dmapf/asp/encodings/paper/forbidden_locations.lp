% Revise-and-Augment-in-Tunnels with tunnel constraints (TC, section 6): an old agent A may not
% visit a forbidden(A,X) location, a vertex outside its tunnel. The controller adds the
% forbidden/2 facts of an agent once, when it first becomes old.
%
% Deviation from the listing, which has one parameterless part
%     #program forbidden_locations.
%     :-  plan(A,T,X), forbidden(A,X), agent(A), time(T).
% Grounded once, that constraint only covers the times T grounded so far: when the makespan later
% grows, step(t) brings plan atoms for new times that it never sees, and old agents could leave
% their tunnels there; grounded again at every change, it would repeat every earlier agent's
% constraints. So the part is parameterised by the agent, as the paper's text puts it ("added for
% every existing agent, if it is not already added before for that agent"), and covers the times
% grounded so far; forbidden_step(t), grounded with every step(t), covers each later time.

#defined forbidden/2.

#program forbidden_locations(a).
% agent a cannot visit location X outside its tunnel
:-  plan(a,T,X), forbidden(a,X), agent(a), time(T).

#program forbidden_step(t).
% no old agent visits a location outside its tunnel at a newly grounded time t
:-  plan(A,t,X), forbidden(A,X), agent(A).
