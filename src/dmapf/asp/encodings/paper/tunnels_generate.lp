% Revise-and-Augment-in-Tunnels with tunnels in the generate rules (TG, section 6): load with
% mapf.lp and new_agent.lp. The fact selects the tunnel variant of the move rules there; every
% vertex starts in every agent's tunnel ("[true]"), and at a change the controller releases the
% tunnel(A,X) atoms of the vertices outside the tunnel of each agent that has just become old.

#program base.
tunnels_in_generate.
#external tunnel(A,X) : agent(A), vertex(X). [true]
