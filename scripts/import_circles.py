#!/usr/bin/env python3
"""Import circles between the top-level modules of each crate (issue 22 item 6).

Reads every `crate::<module>` reference in crates/*/src (comments stripped), builds the
graph of top-level modules per crate and prints its strongly connected components of more
than one module. Exits 1 if there is any, so that scripts/test keeps the crates free of
them. Run from the repository root: python3 scripts/import_circles.py
"""
import re,os,sys,itertools
def mods(crate):
    src=f'crates/{crate}/src'
    g={}
    for root,_,files in os.walk(src):
        for f in files:
            if not f.endswith('.rs'): continue
            path=os.path.join(root,f)
            rel=os.path.relpath(path,src)[:-3].split(os.sep)
            if rel[-1]=='mod': rel=rel[:-1]
            if rel==['lib']: continue
            top=rel[0]
            text=open(path).read()
            text=re.sub(r'//[^\n]*','',text)
            deps=set(re.findall(r'\bcrate::(\w+)',text))
            # super:: from a file at depth 1 refers to crate root items
            g.setdefault(top,set()).update(d for d in deps if d!=top)
    return g
def cycles(g):
    # Tarjan SCC
    index={};low={};st=[];on=set();res=[];i=[0]
    def sc(v):
        index[v]=low[v]=i[0];i[0]+=1;st.append(v);on.add(v)
        for w in g.get(v,()):
            if w not in g: continue
            if w not in index: sc(w);low[v]=min(low[v],low[w])
            elif w in on: low[v]=min(low[v],index[w])
        if low[v]==index[v]:
            comp=[]
            while True:
                w=st.pop();on.discard(w);comp.append(w)
                if w==v:break
            if len(comp)>1: res.append(sorted(comp))
    for v in g:
        if v not in index: sc(v)
    return res
found = False
for c in sorted(os.listdir('crates')):
    if os.path.isdir(f'crates/{c}/src'):
        circles = cycles(mods(c))
        found |= bool(circles)
        print(c, circles or 'no circles')
sys.exit(1 if found else 0)
