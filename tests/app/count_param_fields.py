#!/usr/bin/env python3
"""Counts parameter leaf fields: data members of the parameter structs, with members whose type
is itself a parameter struct expanded recursively (an Eigen vector/matrix/quaternion or a
function pointer counts as one leaf). Usage: tests/app/count_param_fields.py REPO_ROOT [-v]"""
import re, sys, os
root = sys.argv[1]
headers = ['algo/frontend/frontend.h', 'algo/features/feature_tracker.h', 'algo/geometry/ransac.h',
           'algo/geometry/homography.h', 'algo/geometry/essential.h', 'algo/motion_seg/motion_seg.h',
           'algo/motion_seg/multi_view.h', 'algo/frontend/image_difference.h', 'algo/mtt/tracker_params.h',
           'algo/control/follow_params.h', 'algo/control/view_limit.h']
structs = {}
for h in headers:
    p = os.path.join(root, h)
    if not os.path.exists(p): continue
    src = open(p).read()
    src = re.sub(r'//[^\n]*', '', src)
    for m in re.finditer(r'\bstruct\s+(\w+)\s*\{', src):
        name = m.group(1)
        i = m.end(); depth = 1; j = i
        while depth:
            if src[j] == '{': depth += 1
            elif src[j] == '}': depth -= 1
            j += 1
        body = src[i:j-1]
        # keep only depth-0 text of the body (drop nested braces' contents but keep '{}' marker)
        flat = []; d = 0
        for ch in body:
            if ch == '{':
                if d == 0: flat.append('{}')
                d += 1
            elif ch == '}': d -= 1
            elif d == 0: flat.append(ch)
        stmts = ''.join(flat).split(';')
        members = []
        for s in stmts:
            s = ' '.join(s.split())
            if not s or s.startswith(('using ', 'static ', 'enum ', 'friend ', 'struct ', 'template')): continue
            if '(*' in s:  # function pointer member
                members.append(('fnptr', re.search(r'\(\*(\w+)\)', s).group(1))); continue
            decl = s.split('=')[0].split('{}')[0]
            if '(' in decl: continue  # a member function
            # split multiple declarators at top-level commas (not inside <>)
            parts = []; d = 0; cur = ''
            for ch in s:
                if ch in '<(': d += 1
                if ch in '>)': d -= 1
                if ch == ',' and d == 0: parts.append(cur); cur = ''
                else: cur += ch
            parts.append(cur)
            first = parts[0].split('=')[0].replace('{}', '').strip()
            mt = re.match(r'^(.*?)(\w+)$', first)
            if not mt: continue
            typ = mt.group(1).strip()
            members.append((typ, mt.group(2)))
            for extra in parts[1:]:
                nm = extra.split('=')[0].replace('{}', '').strip()
                members.append((typ, nm))
        structs[name] = members
def leaves(name, seen=()):
    n = 0; out = []
    for typ, nm in structs[name]:
        base = typ.split('::')[-1].strip()
        if base in structs and base not in seen and base.endswith(('Params', 'Gains')):
            k, sub = leaves(base, seen + (name,))
            n += k; out += [nm + '.' + x for x in sub]
        else:
            n += 1; out.append(nm)
    return n, out
for top in ['FrontendParams', 'TrackerParams', 'FollowParams']:
    if top not in structs: continue
    n, names = leaves(top)
    own = len(structs[top])
    print(f'{top}: {n} leaf fields ({own} direct members)')
    if '-v' in sys.argv: print('   ', ' '.join(names))
