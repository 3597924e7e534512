"""The critical path of one RK4 substep of the physics kernel (arm::lanes::period_chunk), as a
dataflow graph with unlimited execution ports: a one-off model for experiments/speed/README.md
(ninth pass), not part of the product. It mirrors the kernel's operations (sincos, the
derivative, the RK4 sums, the finite check and the select of the next state; the events are
off the loop-carried chain; the quadrant signs as the eighth pass's compares and blends,
a cycle or two longer than the ninth pass's sign flips) with Skylake-SP's latencies: add, subtract, multiply 4 cycles,
compare-into-mask 3, blend and integer logic 1, division 18 (512-bit) or the argument.

    python3 experiments/speed/probes/dag.py        # 512-bit division (18 cycles)
    python3 experiments/speed/probes/dag.py 11     # 256-bit division
"""
# cmp->mask 3, int and/xor 1.
import sys
DIV = int(sys.argv[1]) if len(sys.argv) > 1 else 18
A=M=4
def op(l,*xs): return max(xs)+l
add=lambda a,b: op(4,a,b); mul=add; sub=add
def div(a,b): return op(DIV,a,b)
C=0  # constants ready at 0
def sincos(x):
    t = add(mul(x,C),C)
    j = sub(t,C)
    r = sub(sub(sub(x,mul(j,C)),mul(j,C)),mul(j,C))
    z = mul(r,r)
    sin_r = add(mul(mul(add(mul(add(mul(C,z),C),z),C),z),r),r)
    cos_r = add(sub(mul(mul(add(mul(add(mul(C,z),C),z),C),z),z),mul(C,z)),C)
    odd = op(1+3, t)  # and + cmpeq
    s = op(1, odd, cos_r, sin_r); c = op(1, odd, sin_r, cos_r)
    sn = op(4, t); cn = op(5, t)
    return op(2, sn, s), op(2, cn, c)   # neg (xor 1) + blend 1
class P:
    def __init__(s,th1,thd1,th2,thd2):
        s.th1,s.thd1,s.th2,s.thd2=th1,thd1,th2,thd2
        s.s1,s.c1=sincos(th1); s.s2,s.c2=sincos(th2)
    def shifted(s,f,k): return P(add(s.th1,mul(f,k[0])),add(s.thd1,mul(f,k[1])),add(s.th2,mul(f,k[2])),add(s.thd2,mul(f,k[3])))
def deriv(z,ref1=0,ref2=0):
    s12 = add(mul(z.s1,z.c2),mul(z.c1,z.s2))
    m11 = add(C,mul(C,z.c2)); m12 = add(C,mul(C,z.c2)); m22=C
    h = mul(C,z.s2)
    tau1 = sub(mul(C,sub(ref1,z.th1)),mul(C,z.thd1))
    tau2 = sub(mul(C,sub(ref2,z.th2)),mul(C,z.thd2))
    g2 = mul(C,s12); g1 = add(mul(C,z.s1),g2)
    rhs1 = sub(add(tau1, mul(h, add(mul(mul(C,z.thd1),z.thd2), mul(z.thd2,z.thd2)))), g1)
    rhs2 = sub(sub(tau2, mul(mul(h,z.thd1),z.thd1)), g2)
    inv = div(C, sub(mul(m11,m22),mul(m12,m12)))
    return (z.thd1, mul(sub(mul(m22,rhs1),mul(m12,rhs2)),inv), z.thd2, mul(sub(mul(m11,rhs2),mul(m12,rhs1)),inv))
z = P(0,0,0,0)
starts=[]
for s in range(30):
    k1=deriv(z); su=k1
    k2=deriv(z.shifted(C,k1)); su=tuple(add(a,mul(C,b)) for a,b in zip(su,k2))
    k3=deriv(z.shifted(C,k2)); su=tuple(add(a,mul(C,b)) for a,b in zip(su,k3))
    k4=deriv(z.shifted(C,k3)); su=tuple(add(a,b) for a,b in zip(su,k4))
    nxt=P(*[add(x,mul(C,d)) for x,d in zip((z.th1,z.thd1,z.th2,z.thd2),su)])
    # finite = abs + cmp, and; select z = blend(!done & finite, next, z)
    fin = op(1+3+1+1, nxt.th1, nxt.thd1, nxt.th2, nxt.thd2)
    sel=lambda a: op(1, fin, a)
    z2=P.__new__(P)
    for a in ('th1','thd1','th2','thd2','s1','c1','s2','c2'): setattr(z2,a,sel(getattr(nxt,a)))
    z=z2; starts.append(z.th1)
print("cycles per substep (steady):", (starts[-1]-starts[9])/20)
