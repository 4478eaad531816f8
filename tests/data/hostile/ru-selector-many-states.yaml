version: 1
kind: rules
imports: [_min-behaviours.yaml]
focus:
  metrics:
    item: {radius: {distance: 2.0, dims: 2}}
conditions:
  idle: "me.holding == none"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {when: idle, run: Wander}
        - {run: Wander}
      transitions: [{when: idle, to: s0}]
    s0:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s1}]
    s1:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s2}]
    s2:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s3}]
    s3:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s4}]
    s4:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s5}]
    s5:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s6}]
    s6:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s7}]
    s7:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s8}]
    s8:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s9}]
    s9:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s10}]
    s10:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s11}]
    s11:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s12}]
    s12:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s13}]
    s13:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s14}]
    s14:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s15}]
    s15:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s16}]
    s16:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s17}]
    s17:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s18}]
    s18:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s19}]
    s19:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s20}]
    s20:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s21}]
    s21:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s22}]
    s22:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s23}]
    s23:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s24}]
    s24:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s25}]
    s25:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s26}]
    s26:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s27}]
    s27:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s28}]
    s28:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s29}]
    s29:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s30}]
    s30:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s31}]
    s31:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s32}]
    s32:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s33}]
    s33:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s34}]
    s34:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s35}]
    s35:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s36}]
    s36:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s37}]
    s37:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s38}]
    s38:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s39}]
    s39:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s40}]
    s40:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s41}]
    s41:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s42}]
    s42:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s43}]
    s43:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s44}]
    s44:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s45}]
    s45:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s46}]
    s46:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s47}]
    s47:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s48}]
    s48:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s49}]
    s49:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s50}]
    s50:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s51}]
    s51:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s52}]
    s52:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s53}]
    s53:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s54}]
    s54:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s55}]
    s55:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s56}]
    s56:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s57}]
    s57:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s58}]
    s58:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s59}]
    s59:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s60}]
    s60:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s61}]
    s61:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s62}]
    s62:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s63}]
    s63:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s64}]
    s64:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s65}]
    s65:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s66}]
    s66:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s67}]
    s67:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s68}]
    s68:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s69}]
    s69:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s70}]
    s70:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s71}]
    s71:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s72}]
    s72:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s73}]
    s73:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s74}]
    s74:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s75}]
    s75:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s76}]
    s76:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s77}]
    s77:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s78}]
    s78:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s79}]
    s79:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s80}]
    s80:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s81}]
    s81:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s82}]
    s82:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s83}]
    s83:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s84}]
    s84:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s85}]
    s85:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s86}]
    s86:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s87}]
    s87:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s88}]
    s88:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s89}]
    s89:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s90}]
    s90:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s91}]
    s91:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s92}]
    s92:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s93}]
    s93:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s94}]
    s94:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s95}]
    s95:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s96}]
    s96:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s97}]
    s97:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s98}]
    s98:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s99}]
    s99:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s100}]
    s100:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s101}]
    s101:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s102}]
    s102:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s103}]
    s103:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s104}]
    s104:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s105}]
    s105:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s106}]
    s106:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s107}]
    s107:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s108}]
    s108:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s109}]
    s109:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s110}]
    s110:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s111}]
    s111:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s112}]
    s112:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s113}]
    s113:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s114}]
    s114:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s115}]
    s115:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s116}]
    s116:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s117}]
    s117:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s118}]
    s118:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s119}]
    s119:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s120}]
    s120:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s121}]
    s121:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s122}]
    s122:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s123}]
    s123:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s124}]
    s124:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s125}]
    s125:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s126}]
    s126:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s127}]
    s127:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s128}]
    s128:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s129}]
    s129:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s130}]
    s130:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s131}]
    s131:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s132}]
    s132:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s133}]
    s133:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s134}]
    s134:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s135}]
    s135:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s136}]
    s136:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s137}]
    s137:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s138}]
    s138:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s139}]
    s139:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s140}]
    s140:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s141}]
    s141:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s142}]
    s142:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s143}]
    s143:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s144}]
    s144:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s145}]
    s145:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s146}]
    s146:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s147}]
    s147:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s148}]
    s148:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s149}]
    s149:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s150}]
    s150:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s151}]
    s151:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s152}]
    s152:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s153}]
    s153:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s154}]
    s154:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s155}]
    s155:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s156}]
    s156:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s157}]
    s157:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s158}]
    s158:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s159}]
    s159:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s160}]
    s160:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s161}]
    s161:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s162}]
    s162:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s163}]
    s163:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s164}]
    s164:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s165}]
    s165:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s166}]
    s166:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s167}]
    s167:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s168}]
    s168:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s169}]
    s169:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s170}]
    s170:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s171}]
    s171:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s172}]
    s172:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s173}]
    s173:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s174}]
    s174:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s175}]
    s175:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s176}]
    s176:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s177}]
    s177:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s178}]
    s178:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s179}]
    s179:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s180}]
    s180:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s181}]
    s181:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s182}]
    s182:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s183}]
    s183:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s184}]
    s184:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s185}]
    s185:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s186}]
    s186:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s187}]
    s187:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s188}]
    s188:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s189}]
    s189:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s190}]
    s190:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s191}]
    s191:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s192}]
    s192:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s193}]
    s193:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s194}]
    s194:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s195}]
    s195:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s196}]
    s196:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s197}]
    s197:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s198}]
    s198:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s199}]
    s199:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s200}]
    s200:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s201}]
    s201:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s202}]
    s202:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s203}]
    s203:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s204}]
    s204:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s205}]
    s205:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s206}]
    s206:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s207}]
    s207:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s208}]
    s208:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s209}]
    s209:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s210}]
    s210:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s211}]
    s211:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s212}]
    s212:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s213}]
    s213:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s214}]
    s214:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s215}]
    s215:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s216}]
    s216:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s217}]
    s217:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s218}]
    s218:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s219}]
    s219:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s220}]
    s220:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s221}]
    s221:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s222}]
    s222:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s223}]
    s223:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s224}]
    s224:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s225}]
    s225:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s226}]
    s226:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s227}]
    s227:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s228}]
    s228:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s229}]
    s229:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s230}]
    s230:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s231}]
    s231:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s232}]
    s232:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s233}]
    s233:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s234}]
    s234:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s235}]
    s235:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s236}]
    s236:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s237}]
    s237:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s238}]
    s238:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s239}]
    s239:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s240}]
    s240:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s241}]
    s241:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s242}]
    s242:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s243}]
    s243:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s244}]
    s244:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s245}]
    s245:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s246}]
    s246:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s247}]
    s247:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s248}]
    s248:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s249}]
    s249:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s250}]
    s250:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s251}]
    s251:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s252}]
    s252:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s253}]
    s253:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s254}]
    s254:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s255}]
    s255:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s256}]
    s256:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s257}]
    s257:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s258}]
    s258:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s259}]
    s259:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s260}]
    s260:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s261}]
    s261:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s262}]
    s262:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s263}]
    s263:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s264}]
    s264:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s265}]
    s265:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s266}]
    s266:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s267}]
    s267:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s268}]
    s268:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s269}]
    s269:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s270}]
    s270:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s271}]
    s271:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s272}]
    s272:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s273}]
    s273:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s274}]
    s274:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s275}]
    s275:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s276}]
    s276:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s277}]
    s277:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s278}]
    s278:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s279}]
    s279:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s280}]
    s280:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s281}]
    s281:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s282}]
    s282:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s283}]
    s283:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s284}]
    s284:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s285}]
    s285:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s286}]
    s286:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s287}]
    s287:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s288}]
    s288:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s289}]
    s289:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s290}]
    s290:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s291}]
    s291:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s292}]
    s292:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s293}]
    s293:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s294}]
    s294:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s295}]
    s295:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s296}]
    s296:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s297}]
    s297:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s298}]
    s298:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s299}]
    s299:
      rules: [{run: Wander}]
      transitions: [{when: idle, to: s300}]
    s300:
      rules: [{run: Wander}]
      final: true
