/* An independent Promela model of the role-swap protocol (docs/protocol.md), written from the rules
 * of protocol/include/roleswap/node.hpp for the differential check against roleswap-check
 * (tests/model/spin_test.sh, bench/model/).
 *
 * The abstraction matches roleswap-check's base configuration with --fifo:
 *   3 robots holding roles 0 1 2, robot 0 the only initiator with one attempt of any changing
 *   proposal, lock_retries 0, max_resends 1, no faults, async timers (an armed timer may fire at any
 *   moment), per-link FIFO channels of capacity 4 (a step that would overfill one waits).
 * With a single attempt the attempt number is implicit: a participant only remembers whether it has
 * accepted (promised) it.
 *
 * Variants: compile with -DHARDENED for the hardened variant (release-before-take: SWAP lets go,
 * COMMIT takes, one recorded decision, released robots ask again), otherwise paper-rollback (the
 * initiator takes its new role when every ACKLOCK is in; a participant takes its role on SWAP; the
 * initiator rolls everyone back if ACKSWAPs are missing).
 *
 * S1 (exclusive roles) is the invariant checked by the monitor process in every reachable state.
 */

#define N 3
#define NONE 255
#define ALL 7            /* every robot's bit */
#define MAX_RESENDS 1

mtype = { LOCK, ACKLOCK, NACK, SWAP, ACKSWAP, COMMIT, ACKCOMMIT, ABORT, ACKABORT };
mtype = { IDLE, LOCKED, RELEASED, LOCKING, SWAPPING, COMMITTING, ROLLING_BACK };

/* link[from * N + to]: type, role (ACKLOCK), plan (SWAP), detail (ack wanted) */
chan link[N * N] = [4] of { mtype, byte, byte, byte, byte, byte };

byte role[N];

/* Scratch for one received message: hidden (not part of the state), which is safe because every use
 * is inside one atomic step that cannot block (each guard checks the room its sends need). */
hidden mtype rx_type;
hidden byte rx_role, rx_p0, rx_p1, rx_p2, rx_detail, rx_from;

#define SEND(f, to, ty, rl, dt) link[(f) * N + (to)] ! ty, rl, plan[0], plan[1], plan[2], dt
#define ROOM(f, to) nfull(link[(f) * N + (to)])

proctype monitor() {
  assert((role[0] == NONE || (role[0] != role[1] && role[0] != role[2])) &&
         (role[1] == NONE || role[1] != role[2]))
}

/* Robot 0: the initiator. */
proctype initiator() {
  mtype phase = IDLE;
  bit armed = 0;
  bit attempts = 1;
  byte acks, resends, role_before;
  byte plan[N];
  bit decided = 0, committed = 0;   /* the recorded decision of the attempt (hardened) */

end:
  do
  /* initiate a swap to any changing proposal */
  :: atomic { phase == IDLE && attempts == 1 && ROOM(0, 1) && ROOM(0, 2) ->
       attempts = 0;
       if
       :: plan[0] = 0; plan[1] = 2; plan[2] = 1
       :: plan[0] = 1; plan[1] = 0; plan[2] = 2
       :: plan[0] = 1; plan[1] = 2; plan[2] = 0
       :: plan[0] = 2; plan[1] = 0; plan[2] = 1
       :: plan[0] = 2; plan[1] = 1; plan[2] = 0
       fi;
       acks = 1; resends = 0; role_before = role[0]; phase = LOCKING;
       SEND(0, 1, LOCK, NONE, 0); SEND(0, 2, LOCK, NONE, 0);
       armed = 1 }
  /* a reply from robot j */
  :: atomic { (nempty(link[1 * N + 0]) || nempty(link[2 * N + 0])) && ROOM(0, 1) && ROOM(0, 2) ->
       if
       :: link[1 * N + 0] ? rx_type, rx_role, rx_p0, rx_p1, rx_p2, rx_detail -> rx_from = 1
       :: link[2 * N + 0] ? rx_type, rx_role, rx_p0, rx_p1, rx_p2, rx_detail -> rx_from = 2
       fi;
#ifdef HARDENED
       if
       :: rx_type == ACKSWAP && phase == IDLE ->
          /* a question about an attempt no longer running: answer with the recorded decision */
          if
          :: decided && committed -> SEND(0, rx_from, COMMIT, NONE, 1)
          :: else -> SEND(0, rx_from, ABORT, NONE, 1)
          fi
       :: rx_type == ACKLOCK && phase == LOCKING && (acks & (1 << rx_from)) == 0 ->
          acks = acks | (1 << rx_from);
          if
          :: acks == ALL ->
             acks = 1; resends = 0; role_before = role[0];
             if :: plan[0] != role[0] -> role[0] = NONE :: else -> skip fi;
             phase = SWAPPING;
             SEND(0, 1, SWAP, NONE, 0); SEND(0, 2, SWAP, NONE, 0);
             armed = 1
          :: else -> skip
          fi
       :: rx_type == NACK && phase == LOCKING ->
          SEND(0, 1, ABORT, NONE, 0); SEND(0, 2, ABORT, NONE, 0);
          phase = IDLE; armed = 0
       :: rx_type == ACKSWAP && phase == COMMITTING -> SEND(0, rx_from, COMMIT, NONE, 1)
       :: rx_type == ACKSWAP && phase == ROLLING_BACK -> SEND(0, rx_from, ABORT, NONE, 1)
       :: rx_type == ACKSWAP && phase == SWAPPING && (acks & (1 << rx_from)) == 0 ->
          acks = acks | (1 << rx_from);
          if
          :: acks == ALL ->   /* decide: commit */
             decided = 1; committed = 1; role[0] = plan[0]; phase = COMMITTING; acks = 1; resends = 0;
             SEND(0, 1, COMMIT, NONE, 1); SEND(0, 2, COMMIT, NONE, 1);
             armed = 1
          :: else -> skip
          fi
       :: (rx_type == ACKCOMMIT && phase == COMMITTING || rx_type == ACKABORT && phase == ROLLING_BACK) && (acks & (1 << rx_from)) == 0 ->
          acks = acks | (1 << rx_from);
          if :: acks == ALL -> phase = IDLE; armed = 0 :: else -> skip fi
       :: else -> skip   /* refused */
       fi
#else
       if
       :: rx_type == ACKLOCK && phase == LOCKING && (acks & (1 << rx_from)) == 0 ->
          acks = acks | (1 << rx_from);
          if
          :: acks == ALL ->   /* the paper: take the new role at once */
             acks = 1; resends = 0; role_before = role[0]; role[0] = plan[0]; phase = SWAPPING;
             SEND(0, 1, SWAP, NONE, 0); SEND(0, 2, SWAP, NONE, 0);
             armed = 1
          :: else -> skip
          fi
       :: rx_type == ACKSWAP && phase == SWAPPING && (acks & (1 << rx_from)) == 0 ->
          acks = acks | (1 << rx_from);
          if :: acks == ALL -> phase = IDLE; armed = 0 :: else -> skip fi
       :: else -> skip
       fi
#endif
     }
  /* the timer fires */
  :: atomic { armed && ROOM(0, 1) && ROOM(0, 2) ->
       armed = 0;
       if
       :: phase == LOCKING ->   /* no retries: give up */
          SEND(0, 1, ABORT, NONE, 0); SEND(0, 2, ABORT, NONE, 0);
          phase = IDLE
       :: phase == SWAPPING && resends < MAX_RESENDS ->
          resends++;
          if :: (acks & 2) == 0 -> SEND(0, 1, SWAP, NONE, 0) :: else -> skip fi;
          if :: (acks & 4) == 0 -> SEND(0, 2, SWAP, NONE, 0) :: else -> skip fi;
          armed = 1
#ifdef HARDENED
       :: phase == SWAPPING && resends >= MAX_RESENDS ->   /* decide: roll back */
          decided = 1; committed = 0; role[0] = role_before; phase = ROLLING_BACK; acks = 1; resends = 0;
          SEND(0, 1, ABORT, NONE, 1); SEND(0, 2, ABORT, NONE, 1);
          armed = 1
       :: (phase == COMMITTING || phase == ROLLING_BACK) && resends < MAX_RESENDS ->
          resends++;
          if
          :: phase == COMMITTING ->
             if :: (acks & 2) == 0 -> SEND(0, 1, COMMIT, NONE, 0) :: else -> skip fi;
             if :: (acks & 4) == 0 -> SEND(0, 2, COMMIT, NONE, 0) :: else -> skip fi
          :: else ->
             if :: (acks & 2) == 0 -> SEND(0, 1, ABORT, NONE, 1) :: else -> skip fi;
             if :: (acks & 4) == 0 -> SEND(0, 2, ABORT, NONE, 1) :: else -> skip fi
          fi;
          armed = 1
       :: (phase == COMMITTING || phase == ROLLING_BACK) && resends >= MAX_RESENDS ->
          phase = IDLE   /* settle without every acknowledgement: released robots ask again */
#else
       :: phase == SWAPPING && resends >= MAX_RESENDS ->   /* the paper's roll-back */
          SEND(0, 1, ABORT, NONE, 0); SEND(0, 2, ABORT, NONE, 0);
          role[0] = role_before; phase = IDLE
#endif
       :: else -> skip
       fi }
  od
}

/* Robots 1 and 2: participants. */
proctype participant(byte me) {
  mtype phase = IDLE;
  bit armed = 0, accepted = 0, applied = 0;
  byte role_before, mine;   /* mine: the role the SWAP's plan gives this robot */
  byte plan[N];             /* unused here; SEND names it */

end:
  do
  :: atomic { nempty(link[0 * N + me]) && ROOM(me, 0) ->
       link[0 * N + me] ? rx_type, rx_role, rx_p0, rx_p1, rx_p2, rx_detail;
       if
       :: me == 1 -> mine = rx_p1
       :: else -> mine = rx_p2
       fi;
       if
       :: rx_type == LOCK ->
          if
          :: (phase == LOCKED || phase == RELEASED) && accepted ->
             if :: phase == LOCKED -> SEND(me, 0, ACKLOCK, role[me], 0) :: else -> skip fi
#ifdef HARDENED
          :: phase == IDLE && accepted -> SEND(me, 0, NACK, NONE, 2)   /* not above the promise: stale */
#endif
          :: phase == IDLE && !accepted ->
             accepted = 1; role_before = role[me]; phase = LOCKED; applied = 0; armed = 1;
             SEND(me, 0, ACKLOCK, role[me], 0)
          :: else -> skip
          fi
       :: rx_type == SWAP ->
          if
#ifdef HARDENED
          :: phase == RELEASED -> SEND(me, 0, ACKSWAP, NONE, 0)   /* duplicate: our ACKSWAP was lost */
          :: phase == LOCKED ->
             if :: mine != role[me] -> role[me] = NONE :: else -> skip fi;   /* let go first */
             phase = RELEASED; armed = 1;
             SEND(me, 0, ACKSWAP, NONE, 0)
#else
          :: phase == LOCKED ->   /* the paper: take the new role at once */
             role[me] = mine; phase = IDLE; armed = 0; applied = 1;
             SEND(me, 0, ACKSWAP, NONE, 0)
#endif
          :: else -> skip
          fi
#ifdef HARDENED
       :: rx_type == COMMIT || rx_type == ABORT ->
          if
          :: phase == IDLE && accepted && applied ->   /* already applied: acknowledge again */
             if
             :: rx_type == COMMIT -> SEND(me, 0, ACKCOMMIT, NONE, 0)
             :: rx_type == ABORT && rx_detail -> SEND(me, 0, ACKABORT, NONE, 0)
             :: else -> skip
             fi
          :: rx_type == COMMIT && phase == RELEASED ->
             role[me] = mine; phase = IDLE; armed = 0; applied = 1;
             SEND(me, 0, ACKCOMMIT, NONE, 0)
          :: rx_type == ABORT && (phase == LOCKED || phase == RELEASED) ->
             role[me] = role_before; phase = IDLE; armed = 0; applied = 1;
             if :: rx_detail -> SEND(me, 0, ACKABORT, NONE, 0) :: else -> skip fi
          :: else -> skip
          fi
#else
       :: rx_type == ABORT ->
          if
          :: phase == IDLE && accepted && applied ->   /* the roll-back reaches a robot that took its SWAP */
             applied = 0; role[me] = role_before
          :: phase == LOCKED ->
             role[me] = role_before; phase = IDLE; armed = 0; applied = 1
          :: else -> skip
          fi
#endif
       :: else -> skip
       fi }
  :: atomic { armed && ROOM(me, 0) ->
       armed = 0;
       if
       :: phase == LOCKED -> phase = IDLE   /* no progress: unlock */
#ifdef HARDENED
       :: phase == RELEASED -> SEND(me, 0, ACKSWAP, NONE, 0); armed = 1   /* ask for the outcome again */
#endif
       :: else -> skip
       fi }
  od
}

init {
  atomic { role[0] = 0; role[1] = 1; role[2] = 2; run monitor(); run initiator(); run participant(1); run participant(2) }
}
