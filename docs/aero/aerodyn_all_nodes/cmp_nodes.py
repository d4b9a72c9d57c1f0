import numpy as np, sys
def read_out(p):
    L=open(p).read().splitlines()
    i=[k for k,l in enumerate(L) if l.split()[:1]==['Time']][0]
    names=L[i].split(); data=np.array([[float(x) for x in l.split()] for l in L[i+2:] if l.strip()])
    return {n:data[:,k] for k,n in enumerate(names)}
def read_csv(p):
    import csv
    r=list(csv.reader(open(p)))
    names=[h.split(' [')[0] for h in r[0]]; data=np.array([[float(x) for x in row] for row in r[1:]])
    return {n:data[:,k] for k,n in enumerate(names)}
for case,ours,oursn in [(3,'/tmp/ours25/steady_points_fixed.csv','/tmp/ours25nods/steady_points_fixed.csv')]:
    a=read_out(f'sp.{case}.out'); an=read_out(f'sp_noUA.{case}.out'); o=read_csv(ours); on=read_csv(oursn)
    m=lambda d,k: d[k][-80:].mean()
    print("RtAeroPwr kW: AD UA %.1f  AD noUA %.1f | ours DS %.1f  ours noDS %.1f"%(m(a,'RtAeroPwr')/1e3,m(an,'RtAeroPwr')/1e3,m(o,'RtAeroPwr'),m(on,'RtAeroPwr')))
    print("node  Alpha AD/ours   Cl AD(UA) AD(noUA) ours(DS) ours(noDS)  UAflag x4")
    for j in range(1,20):
        k=f'AB1N{j:03d}'
        print("%2d  %7.3f %7.3f   %7.4f %7.4f %7.4f %7.4f  %4.0f %6.3f"%(j,m(a,k+'Alpha'),m(o,f'B1N{j}Alpha'),m(a,k+'Cl'),m(an,k+'Cl'),m(o,f'B1N{j}Cl'),m(on,f'B1N{j}Cl'),m(a,k+'UA_Flag'),m(a,k+'UA_x4')))
print()
a=read_out('sp.3.out'); o=read_csv('/tmp/ours25/steady_points_fixed.csv')
span=np.array([0, 1.3667, 4.1, 6.8333, 10.25, 14.35, 18.45, 22.55, 26.65, 30.75, 34.85, 38.95, 43.05, 47.15, 51.25, 54.6667, 57.4, 60.1333, 61.4999])+1.5
om=12.1*2*np.pi/60
m=lambda d,k: d[k][-80:].mean()
fyA=np.array([m(a,f'AB1N{j:03d}Fy') for j in range(1,20)])
fyO=np.array([m(o,f'B1N{j}Fy') if f'B1N{j}Fy' in o else np.nan for j in range(1,20)])
fxA=np.array([m(a,f'AB1N{j:03d}Fx') for j in range(1,20)])
fxO=np.array([m(o,f'B1N{j}Fx') if f'B1N{j}Fx' in o else np.nan for j in range(1,20)])
for j in range(19): print("%2d r %6.2f  Fy AD %9.2f ours %9.2f   Fx AD %9.2f ours %9.2f"%(j+1,span[j],fyA[j],fyO[j],fxA[j],fxO[j]))
def P(fy): return 3*om*np.trapezoid(fy*span,span)
print("trapz power AD %.1f kW, ours %.1f kW; AD without tip load %.1f kW"%(P(fyA)/1e3,P(fyO)/1e3,P(np.where(np.arange(19)==18,0,fyA))/1e3))
